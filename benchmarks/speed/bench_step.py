"""Time the full delta-LES-SPH RK4 step on `dam_break_3d` at several particle counts, with the paper's scheme (the
davinci_jet model: Smagorinsky C_S = 0.18, h = 1.5 dx, R = 3 dx; the product default since decision 020 is C_S = 0,
h = 2 dx, which --set h_factor=2 --set C_S=0 times); --set overrides it.

    python benchmarks/speed/bench_step.py --device cuda [--sizes 1e6,8e6,27e6,50e6] [--steps 20] [--shuffle] [--paths ...]
        [--json out.json]

Paths (--paths, comma separated; default hashgrid,verlet):
    hashgrid       the one-loop kernels over the hash grid (Performance(neighbour_list=False): the lean path)
    verlet         the one-loop kernels over the Verlet list, skin 0.1 R (Performance(neighbour_list=True), the CUDA
                   default); verlet_skin05 / verlet_skin20: skin 0.05 R / 0.2 R; verlet_always: rebuilt every stage
                   (skin 0); verlet_skipgrid: the hash grid only built when the list is (wp.capture_if, experimental);
                   verlet_bd256 / verlet_bd64: 256 / 64 threads per block
    reference, optimised, optimised_half_cells, optimised_bd256, optimised_bd64: the performance paths (optimised =
                   Performance(), i.e. the default of the device)

An earlier version of the code is timed with its own copy of this script, from its commit's tree:
benchmarks/speed/ab_step.sh runs two or more trees alternately on one warm card (docs/performance.md#ab).

Prints, per size: fluid/total particles, ms per step, particle-steps/s (fluid particles x steps / s), neighbour
interactions/s (fluid pair visits of the two full passes, gradients and RHS, x stages / s; the
free-surface passes visit neighbours only near the surface in the optimised path), bytes per particle from Warp's device
allocator (CUDA mempool; "arrays": the solver's own arrays counted, on any device, without the hash grid's ~30 B), and ms
per pass (each pass launched alone, averaged; "neighbours" = hash grid + a forced list rebuild, "grid_build" = the hash
grid alone).  Verlet paths also report list entries per particle (candidates a pass visits) and list rebuilds per step.
The last lines are a short table: one row per size and path, and the speed-up of each path over the first.
"""
from __future__ import annotations

import argparse
import copy
import gc
import json
import platform
import sys
import time

import numpy as np
import warp as wp

import warp_sph as ws
from warp_sph import Kind, scenes
from warp_sph.device import resolve_device

# forward-only kernels, as the package's own (a module option; wp.config is left alone)
wp.set_module_options({"enable_backward": False})

# dam_break_3d: fluid column 0.4 x 0.6 x 0.6 m, resolution = 0.6 / dx  =>  N_fluid = 0.6667 res^3
COLUMN_VOLUME_OVER_H3 = 0.4 * 0.6 * 0.6 / 0.6**3


def resolution_for(n_fluid):
    return max(4, int(round((n_fluid / COLUMN_VOLUME_OVER_H3) ** (1.0 / 3.0))))


def time_passes(solver, reps=5):
    """ms per pass, each launched `reps` times alone on the current state (the solver's own launches)."""
    dev = solver.device
    launches = {
        "grid_build": solver.launch_grid,
        "neighbours": lambda: (solver.invalidate_neighbours(), solver.launch_neighbours()),
        "eos": solver.launch_eos,
        "walls": solver.launch_walls,
        "gradients": solver.launch_gradients,
        "free_surface": solver.launch_free_surface,
        "shift": solver.launch_shift,
        "rhs": solver.launch_rhs,
    }
    out = {}
    with wp.ScopedDevice(dev):
        solver.refresh()
        for name, fn in launches.items():
            fn()
            wp.synchronize_device(dev)
            t = time.perf_counter()
            for _ in range(reps):
                fn()
            wp.synchronize_device(dev)
            out[name] = 1e3 * (time.perf_counter() - t) / reps
    return out


PATHS = {"hashgrid": lambda: ws.Performance(neighbour_list=False),
         "verlet": lambda: ws.Performance(neighbour_list=True),
         "verlet_skin05": lambda: ws.Performance(neighbour_list=True, verlet_skin=0.05),
         "verlet_skin20": lambda: ws.Performance(neighbour_list=True, verlet_skin=0.2),
         "verlet_always": lambda: ws.Performance(neighbour_list=True, verlet_skin=0.0),
         "verlet_skipgrid": lambda: ws.Performance(neighbour_list=True, verlet_skip_grid=True),
         "verlet_bd256": lambda: ws.Performance(neighbour_list=True, block_dim=256),
         "verlet_bd64": lambda: ws.Performance(neighbour_list=True, block_dim=64),
         "reference": ws.Performance.reference, "optimised": ws.Performance,
         "optimised_half_cells": lambda: ws.Performance(grid_cell_factor=0.5),
         "optimised_bd256": lambda: ws.Performance(block_dim=256),
         "optimised_bd64": lambda: ws.Performance(block_dim=64)}


@wp.kernel
def count_candidates(grid: wp.uint64, x: wp.array(dtype=wp.vec3), kind: wp.array(dtype=wp.int32), R: float,
                     cand: wp.array(dtype=wp.int32), nbrs: wp.array(dtype=wp.int32)):
    """Hash-grid candidates a query returns (every point of the visited cells) against those within R."""
    i = wp.tid()
    if kind[i] != 0:
        return
    xi = x[i]
    q = wp.hash_grid_query(grid, xi, R)
    j = int(0)
    c = int(0)
    n = int(0)
    while wp.hash_grid_query_next(q, j):
        c += 1
        if wp.length(x[j] - xi) < R:
            n += 1
    cand[i] = c
    nbrs[i] = n


def candidate_ratio(solver):
    st = solver.state
    n = solver.n
    cand = wp.zeros(n, dtype=wp.int32, device=solver.device)
    nbrs = wp.zeros(n, dtype=wp.int32, device=solver.device)
    solver.launch_grid()
    wp.launch(count_candidates, n, [solver.grid.id, st.x, st.kind, float(solver.prm.R), cand, nbrs],
              device=solver.device)
    c, nb = cand.numpy(), nbrs.numpy()
    fl = st.kind.numpy() == ws.Kind.FLUID
    return float(c[fl].mean()), float(nb[fl].mean())


def array_bytes(solver):
    """Bytes of the solver's device arrays (state, scratch, Verlet list), without the hash grid's own buffers."""
    seen, total = set(), 0
    for obj in (solver.state, solver.scratch, solver.nlist):
        if obj is None:
            continue
        for a in vars(obj).values():
            if isinstance(a, wp.array) and id(a) not in seen:
                seen.add(id(a))
                total += a.capacity
    return total


# the scheme of the paper's run, whose speed this benchmark projects (docs/performance.md)
PAPER_SCHEME = {"h_factor": 1.5, "C_S": 0.18}


def build_pset(n_target, model=None, shuffle=False):
    pset = scenes.load("dam_break_3d", resolution=resolution_for(n_target), model=model).build()
    if shuffle:  # a well-mixed particle order, as after a long run, instead of the lattice order of a fresh scene
        order = np.random.default_rng(0).permutation(pset.n)
        for f in ("x", "v", "rhop", "mass", "kind", "phase", "wall_mirror"):
            setattr(pset, f, getattr(pset, f)[order])
    return pset


def bench_size(n_target, device, steps, model=None, path="optimised", shuffle=False, pset=None):
    res = resolution_for(n_target)
    dev = resolve_device(device)
    if pset is None:
        pset = build_pset(n_target, model, shuffle)
    wp.synchronize_device(dev)
    mem0 = wp.get_mempool_used_mem_current(dev) if dev.is_cuda else 0
    perf = PATHS[path]()
    sim = ws.Simulation(copy.deepcopy(pset), device=device, quiet=True, check_every=max(steps, 1), performance=perf)
    wp.synchronize_device(dev)
    mem1 = wp.get_mempool_used_mem_current(dev) if dev.is_cuda else 0
    sim.advance(3)  # compile, capture the graph, first reorder, warm up
    wp.synchronize_device(dev)
    nl = sim.solver.nlist
    builds0 = nl.builds_count() if nl is not None else 0
    t = time.perf_counter()
    sim.advance(steps)
    wp.synchronize_device(dev)
    wall = time.perf_counter() - t
    builds = (nl.builds_count() - builds0) if nl is not None else 0
    list_mean = float(nl.count.numpy()[: sim.solver.n][sim.solver.state.kind.numpy()[: sim.solver.n] == ws.Kind.FLUID].mean()) \
        if nl is not None else float("nan")
    nf = sim.pset.n_fluid
    with wp.ScopedDevice(dev):
        sim.solver.refresh()  # neighbour counts of the current state (a reorder reuses that array as a buffer)
    kind = sim.solver.state.kind.numpy()
    nneigh = sim.solver.scratch.nneigh.numpy()
    pairs = float(nneigh[kind == Kind.FLUID].sum())
    stages = len(sim.solver.stages) + 1
    fluid_passes = 2  # the two full neighbour passes (gradients, rhs): the same count for every code path
    passes = time_passes(sim.solver)
    cand, nbrs = candidate_ratio(sim.solver)
    bpp = (mem1 - mem0) / sim.pset.n if dev.is_cuda else float("nan")
    arrays_bpp = array_bytes(sim.solver) / sim.pset.n
    sim_perf = sim.performance
    max_n = nl.max_n if nl is not None else 0
    note = sim.solver.list_note
    del sim
    return {
        "path": path,
        "shuffled": shuffle,
        "performance": {k: getattr(sim_perf, k) for k in ("reorder_every", "cuda_graph", "surface_scatter",
                                                           "grid_cell_factor", "block_dim", "neighbour_list",
                                                           "verlet_skin", "max_neighbours", "verlet_skip_grid")},
        "list_note": note,
        "max_neighbours": max_n,
        "list_entries_mean": list_mean,
        "list_builds_per_step": builds / steps,
        "target": n_target,
        "resolution": res,
        "fluid": nf,
        "total": int(len(kind)),
        "ms_per_step": 1e3 * wall / steps,
        "particle_steps_per_s": nf * steps / wall,
        "interactions_per_s": pairs * fluid_passes * stages * steps / wall,
        "neighbours_mean": pairs / nf,
        "candidates_mean": cand,
        "candidates_per_neighbour": cand / max(nbrs, 1e-9),
        "bytes_per_particle": bpp,
        "array_bytes_per_particle": arrays_bpp,
        "ms_per_pass": passes,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cuda" if "--cpu" not in (argv or sys.argv) else "cpu")
    ap.add_argument("--sizes", default="1e6,8e6,27e6,50e6", help="target fluid particle counts, comma separated")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--paths", default="hashgrid,verlet", help="code paths to time, comma separated: "
                    + ", ".join(PATHS))
    ap.add_argument("--shuffle", action="store_true", help="start from a random particle order (as after mixing)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="Model overrides")
    ap.add_argument("--json", default=None, help="write results to this JSON file")
    a = ap.parse_args(argv)
    from warp_sph.model import model_settings

    model = dict(PAPER_SCHEME, **model_settings(a.set))
    dev = resolve_device(a.device)
    rows = []
    paths = a.paths.split(",")
    bad = [p for p in paths if p not in PATHS]
    if bad:
        raise SystemExit(f"--paths: unknown path(s) {bad}; available: {list(PATHS)}")
    for s in a.sizes.split(","):
        t0 = time.perf_counter()
        pset = build_pset(int(float(s)), model, a.shuffle)
        print(f"[bench] built {pset.n:,d} particles in {time.perf_counter() - t0:.1f} s", flush=True)
        for path in paths:
            rows.append(bench_size(int(float(s)), a.device, a.steps, model, path, a.shuffle, pset=pset))
            gc.collect()
            r = rows[-1]
            print(f"[bench] {path:<9} {r['fluid']:>10,d} fluid  {r['ms_per_step']:9.2f} ms/step  {r['particle_steps_per_s']:.3e} "
                  f"particle-steps/s  {r['interactions_per_s']:.3e} interactions/s  {r['bytes_per_particle']:.0f} B/particle  "
                  f"({r['array_bytes_per_particle']:.0f} B arrays)  {r['candidates_per_neighbour']:.2f} grid candidates/"
                  f"neighbour  list {r['list_entries_mean']:.1f} entries (max {r['max_neighbours']}), "
                  f"{r['list_builds_per_step']:.2f} rebuilds/step" + (f"  NOTE {r['list_note']}" if r["list_note"] else ""),
                  flush=True)
    info = {"device": dev.alias, "card": dev.name, "warp": wp.__version__, "date": time.strftime("%Y-%m-%d"),
            "host": platform.node(), "model_overrides": model, "rows": rows}
    print(f"\ncard: {dev.name}   warp {wp.__version__}   scene dam_break_3d, RK4, float32")
    hdr = f"{'path':<15} {'fluid':>11} {'total':>11} {'ms/step':>9} {'p-steps/s':>10} {'inter/s':>10} {'nbrs':>5} {'B/p':>6}  ms per pass"
    print(hdr)
    for r in rows:
        pp = " ".join(f"{k}={v:.2f}" for k, v in r["ms_per_pass"].items())
        print(f"{r['path']:<15} {r['fluid']:>11,d} {r['total']:>11,d} {r['ms_per_step']:>9.2f} {r['particle_steps_per_s']:>10.3e} "
              f"{r['interactions_per_s']:>10.3e} {r['neighbours_mean']:>5.0f} {r['bytes_per_particle']:>6.0f}  {pp}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(info, f, indent=2)
    print_summary(rows, dev)
    return 0


def print_summary(rows, dev):
    """The short table, last: per size and path the step rate, the heavy passes, memory, and the speed-up over the
    first path of the same size."""
    print(f"\nsummary ({dev.name}; speed-up over the first path of each size; gradients/rhs pairs/s = neighbours within R "
          f"x fluid / pass time)")
    print(f"{'size':>10} {'path':<15} {'p-steps/s':>10} {'speed-up':>8} {'ms/step':>9} {'grad ms':>8} {'rhs ms':>8} "
          f"{'grad pairs/s':>12} {'rhs pairs/s':>12} {'B/p':>6} {'arr B/p':>7} {'list':>6} {'reb/st':>6}")
    base = {}
    for r in rows:
        b = base.setdefault(r["target"], r["particle_steps_per_s"])
        mp = r["ms_per_pass"]
        pairs = r["neighbours_mean"] * r["fluid"]
        gps = pairs / (1e-3 * mp["gradients"]) if mp.get("gradients", 0) > 0 else float("nan")
        rps = pairs / (1e-3 * mp["rhs"]) if mp.get("rhs", 0) > 0 else float("nan")
        print(f"{r['target']:>10.3g} {r['path']:<15} {r['particle_steps_per_s']:>10.3e} {r['particle_steps_per_s'] / b:>7.2f}x "
              f"{r['ms_per_step']:>9.2f} {mp.get('gradients', float('nan')):>8.2f} {mp.get('rhs', float('nan')):>8.2f} "
              f"{gps:>12.3e} {rps:>12.3e} {r['bytes_per_particle']:>6.0f} {r['array_bytes_per_particle']:>7.0f} "
              f"{r['list_entries_mean']:>6.1f} {r['list_builds_per_step']:>6.2f}")


if __name__ == "__main__":
    sys.exit(main())
