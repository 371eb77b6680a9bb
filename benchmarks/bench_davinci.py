"""Time the davinci_jet scene (issue 5): build, particle count, step time, time step and its limits, projected wall
time of a run of T seconds.

    python benchmarks/bench_davinci.py --device cuda --resolution 20 [--phases 1] [--steps 100] [--project 10.4]
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
import warp as wp

import warp_sph as ws
from warp_sph.simulation import resolve_device


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--resolution", type=int, default=20)
    ap.add_argument("--phases", type=int, default=1)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--check-every", type=int, default=20)
    ap.add_argument("--project", type=float, default=10.4, help="physical time [s] to project the wall time for")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    dev = resolve_device(a.device)
    t0 = time.perf_counter()
    scene = ws.scenes.load("davinci_jet", resolution=a.resolution, phases=a.phases)
    pset = scene.build()
    t_build = time.perf_counter() - t0
    mem0 = wp.get_mempool_used_mem_current(dev) if dev.is_cuda else 0
    t0 = time.perf_counter()
    sim = ws.Simulation(pset, device=a.device, quiet=True, check_every=a.check_every)
    wp.synchronize_device(dev)
    t_setup = time.perf_counter() - t0
    mem1 = wp.get_mempool_used_mem_current(dev) if dev.is_cuda else 0
    sim.advance(a.check_every)  # compile, capture, first conversions
    wp.synchronize_device(dev)
    t_sim0, n0 = sim.time, sim.solver.n
    t0 = time.perf_counter()
    sim.advance(a.steps)
    wp.synchronize_device(dev)
    wall = time.perf_counter() - t0
    dt_mean = (sim.time - t_sim0) / a.steps
    lim = sim.dt_limits()
    m = scene.metrics(sim.snapshot())
    ms = 1e3 * wall / a.steps
    steps_proj = a.project / dt_mean
    out = {"card": dev.name, "device": dev.alias, "warp": wp.__version__, "date": time.strftime("%Y-%m-%d"),
           "resolution": a.resolution, "phases": a.phases, "particles": int(sim.solver.n), "fluid": int(sim.n_fluid),
           "capacity": int(sim.solver.capacity), "build_s": t_build, "setup_s": t_setup, "steps": a.steps,
           "ms_per_step": ms, "particle_steps_per_s": sim.n_fluid * a.steps / wall,
           "bytes_per_particle_slot": (mem1 - mem0) / sim.solver.capacity if dev.is_cuda else float("nan"),
           "simulated_time": sim.time, "dt_mean": dt_mean, "dt_limits_last": lim,
           "projected_steps": steps_proj, "projected_hours": steps_proj * ms / 3.6e6, "project_time": a.project,
           "particles_start_of_timing": int(n0), "metrics": m}
    print(json.dumps(out, indent=1, default=float))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
