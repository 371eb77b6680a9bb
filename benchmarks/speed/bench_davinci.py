"""Time the davinci_jet scene: build, particle count, step time, time step and its limits, projected wall time of a
run of T seconds, for one or more code paths in the same process.

    python benchmarks/speed/bench_davinci.py --device cuda --resolution 20 [--phases 1] [--steps 100] [--project 10.4]
        [--paths hashgrid,verlet] [--json out.json]

--paths: Performance settings by name (benchmarks/speed/bench_step.py PATHS); each path builds the scene and runs it from
t = 0.  A short table (ms/step, particle-steps/s, speed-up over the first path) is printed last.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import warp as wp

import warp_sph as ws
from warp_sph import scenes
from warp_sph.device import resolve_device

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_step import PATHS  # noqa: E402


def run_path(a, dev, perf):
    """Build the scene, run check_every warm-up steps (compile, capture, first conversions), time a.steps steps."""
    t0 = time.perf_counter()
    scene = scenes.load("davinci_jet", resolution=a.resolution, phases=a.phases)
    pset = scene.build()
    t_build = time.perf_counter() - t0
    mem0 = wp.get_mempool_used_mem_current(dev) if dev.is_cuda else 0
    t0 = time.perf_counter()
    sim = ws.Simulation(pset, device=a.device, quiet=True, check_every=a.check_every, performance=perf)
    wp.synchronize_device(dev)
    t_setup = time.perf_counter() - t0
    mem1 = wp.get_mempool_used_mem_current(dev) if dev.is_cuda else 0
    sim.advance(a.check_every)
    wp.synchronize_device(dev)
    t_sim0, n0 = sim.time, sim.solver.n
    t0 = time.perf_counter()
    sim.advance(a.steps)
    wp.synchronize_device(dev)
    wall = time.perf_counter() - t0
    dt_mean = (sim.time - t_sim0) / a.steps
    ms = 1e3 * wall / a.steps
    steps_proj = a.project / dt_mean
    out = {"card": dev.name, "device": dev.alias, "warp": wp.__version__, "date": time.strftime("%Y-%m-%d"),
           "resolution": a.resolution, "phases": a.phases, "particles": int(sim.solver.n), "fluid": int(sim.n_fluid),
           "capacity": int(sim.solver.capacity), "build_s": t_build, "setup_s": t_setup, "steps": a.steps,
           "ms_per_step": ms, "particle_steps_per_s": sim.n_fluid * a.steps / wall,
           "bytes_per_particle_slot": (mem1 - mem0) / sim.solver.capacity if dev.is_cuda else float("nan"),
           "simulated_time": sim.time, "dt_mean": dt_mean, "dt_limits_last": sim.dt_limits(),
           "projected_steps": steps_proj, "projected_hours": steps_proj * ms / 3.6e6, "project_time": a.project,
           "particles_start_of_timing": int(n0), "metrics": scene.metrics(sim.snapshot())}
    del sim
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--resolution", type=int, default=20)
    ap.add_argument("--phases", type=int, default=1)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--check-every", type=int, default=20)
    ap.add_argument("--project", type=float, default=10.4, help="physical time [s] to project the wall time for")
    ap.add_argument("--paths", default="verlet", help="Performance paths, comma separated: " + ", ".join(PATHS))
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    paths = a.paths.split(",")
    bad = [p for p in paths if p not in PATHS]
    if bad:
        raise SystemExit(f"--paths: unknown path(s) {bad}; available: {list(PATHS)}")
    dev = resolve_device(a.device)
    results = []
    for path in paths:
        r = dict(path=path, **run_path(a, dev, PATHS[path]()))
        results.append(r)
        print(json.dumps(r, indent=1, default=float), flush=True)
        if a.json:
            with open(a.json, "w") as f:
                json.dump(results, f, indent=1, default=float)
    print(f"\n| path | card | particles | fluid | ms/step | particle-steps/s | speed-up | dt mean [s] | "
          f"hours for {a.project} s |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        print(f"| {r['path']} | {r['card']} | {r['particles']} | {r['fluid']} | {r['ms_per_step']:.2f} | "
              f"{r['particle_steps_per_s']:.3e} | {results[0]['ms_per_step'] / r['ms_per_step']:.2f} | "
              f"{r['dt_mean']:.3e} | {r['projected_hours']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
