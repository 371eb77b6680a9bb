"""Time the post-processing of one output frame against solver steps on `dam_break_3d`.

    python benchmarks/speed/bench_post.py --device cuda --resolution 196 [--steps 20] [--q 200] [--json out.json]
    python benchmarks/speed/bench_post.py --device cpu --resolution 8 --steps 2          # small CPU check

resolution 196 gives 5.02M fluid particles (N_fluid = 0.6667 res^3).  Measured, each after a warm-up that compiles
every kernel on a small scene: `steps` solver steps; then one output frame's post-processing: the snapshot
(refresh + diagnostics Q/vorticity + device-to-host copy), the diagnostics kernel alone, grid sampling + marching
cubes of the Q iso-surface and the free surface, and the USD frame write (layer, top stage; the static layer with
the walls' mesh is written before timing).  Prints one JSON object.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time

import warp as wp

import warp_sph as ws
from warp_sph import scenes
from warp_sph.device import resolve_device
from warp_sph.post.diagnostics import particle_diagnostics
from warp_sph.render.iso import snapshot_surfaces
from warp_sph.render.usd import UsdRunWriter


def _sync(dev):
    wp.synchronize_device(dev)
    return time.perf_counter()


def post_frame(sim, writer, q_iso, dev):
    """Seconds of each post-processing stage of one frame at the simulation's current state."""
    t0 = _sync(dev)
    snap = sim.snapshot()
    t1 = _sync(dev)
    with wp.ScopedDevice(dev):
        particle_diagnostics(sim.solver)
    t2 = _sync(dev)
    meshes = snapshot_surfaces(snap, q_iso, device=dev)
    t3 = _sync(dev)
    snap["output_index"] = len(writer.frames)
    writer.write_frame(snap, meshes)
    t4 = time.perf_counter()
    return {"snapshot_with_diagnostics_s": t1 - t0, "diagnostics_kernel_s": t2 - t1, "grid_and_marching_cubes_s": t3 - t2,
            "usd_frame_write_s": t4 - t3, "total_s": (t1 - t0) + (t3 - t2) + (t4 - t3),
            "faces_Q": meshes["Q"].n_faces, "faces_free_surface": meshes["free_surface"].n_faces,
            "usd_frame_bytes": writer.stats[-1]["bytes"]}


def run(resolution, device="cpu", steps=20, q_iso=200.0, out=None):
    dev = resolve_device(device)
    out = out or tempfile.mkdtemp(prefix="bench_post_")
    # warm-up: compile the solver, diagnostics, sampling and marching-cubes kernels on a small scene
    small = ws.Simulation(scenes.load("dam_break_3d", resolution=6), device=device, quiet=True)
    small.advance(1)
    w0 = UsdRunWriter(os.path.join(out, "warmup_usd"), 0.01, q_iso=q_iso, device=dev)
    post_frame(small, w0, q_iso, dev)

    sim = ws.Simulation(scenes.load("dam_break_3d", resolution=resolution), device=device, quiet=True,
                        check_every=max(steps, 1))
    sim.advance(3)  # first reorder, graph capture, warm caches
    t0 = _sync(dev)
    sim.advance(steps)
    t_steps = _sync(dev) - t0
    writer = UsdRunWriter(os.path.join(out, "usd"), 0.01, q_iso=q_iso, device=dev)
    writer.prepare(sim.snapshot())  # the walls' mesh: once per run, not per frame
    post = post_frame(sim, writer, q_iso, dev)
    n_f = sim.pset.n_fluid
    return {"device": dev.alias, "device_name": dev.name, "host": platform.node(), "resolution": resolution,
            "fluid_particles": n_f, "total_particles": sim.pset.n, "steps": steps, "steps_s": t_steps,
            "ms_per_step": 1e3 * t_steps / max(steps, 1), "post": post,
            "post_over_steps": post["total_s"] / max(t_steps, 1e-12),
            "usd_bytes_per_particle_frame": post["usd_frame_bytes"] / max(n_f, 1), "out": out}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--device", default="cuda" if wp.is_cuda_available() else "cpu")
    p.add_argument("--resolution", type=int, default=196, help="dam_break_3d resolution (196: 5.02M fluid)")
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--q", type=float, default=200.0, help="Q iso-surface value [1/s^2]")
    p.add_argument("--out", help="folder for the USD output (default: a temporary folder)")
    p.add_argument("--json", help="also write the result to this file")
    a = p.parse_args(argv)
    r = run(a.resolution, a.device, a.steps, a.q, a.out)
    txt = json.dumps(r, indent=2)
    print(txt)
    if a.json:
        with open(a.json, "w") as f:
            f.write(txt + "\n")
    return r


if __name__ == "__main__":
    main(sys.argv[1:])
