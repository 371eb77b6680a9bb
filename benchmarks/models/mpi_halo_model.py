"""Halo volume vs subdomain size of the MPI slab decomposition, and a projection of the parallel efficiency
on 2-8 GPUs of one node.

    python benchmarks/models/mpi_halo_model.py [--scene dam_break_3d --resolutions 20 40 80] [--ranks 2 4 8]
                                        [--throughput 1.7e7] [--out benchmarks/results/mpi_halo_model.json]

Counted with the decomposition code the MPI runs use (warp_sph/parallel/decomposition.py: balanced_slabs at the
particle-count quantiles, halo_width from the chained passes, Slabs.in_extended): for the scene's initial particles,
every rank's owned fluid, ghost particles (fluid and buffer particles of the other slabs within the ghost layer) and
walls.  Only host numpy: no time step runs.

Time model of one step on rank r (no overlap of communication and computation):
  compute    (owned + ghosts + KAPPA walls) / (N_fluid + KAPPA N_walls) x N_fluid / S   (ghosts are evaluated and
             integrated like owned particles; S = the measured one-GPU throughput in fluid particle-steps/s;
             KAPPA = cost of a wall particle relative to a fluid one, assumed)
  exchange   per RK stage (3 for RK4) the ghosts' stage state, 28 B each (x, v, rho - rho0 as float32), and once per
             step the migration + new ghost layer, 56 B per ghost (the full record); each message pays a latency
  (a) as implemented (host-staged): per stage D2H of the owned stage state and H2D of the ghosts over PCIe, the
      MPI exchange through host memory; per step D2H of the owned and H2D of the whole local set
  (b) device-resident (GPU-direct / NCCL over NVLink): only the ghosts' bytes, over NVLink
  (c) as (b) with a thin ghost layer W = R + 2 (motion in one step) and an exchange after every chained pass
      (chained passes + 1 exchanges per stage, 28 B per ghost each): fewer ghosts to compute, more messages
Efficiency E(P) = t(1 GPU) / (P x max_r t_r(P)).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from warp_sph import Kind
from warp_sph.errors import ConfigError
from warp_sph.kernels.enums import WALL_KINDS
from warp_sph.parallel.decomposition import (
    balanced_slabs,
    chained_neighbour_passes,
    decomposition_axis,
    halo_width,
    histogram_edges,
    local_histogram,
    step_displacement_bound,
)
from warp_sph.solver import RK_TABLES, pass_config

KAPPA = 0.25  # a wall particle's cost relative to a fluid particle's (walls pass + as neighbours), assumed
B_STAGE, B_RECORD = 28, 56  # bytes per ghost per stage refresh / per migration record (warp_sph/parallel/halo.py)
LINKS = {  # assumed effective bandwidths [B/s] and latency per exchange [s]
    "pcie": 25e9,       # H100 PCIe Gen5 x16: 64 GB/s per direction peak; ~25 GB/s effective with staging copies
    "host_mpi": 10e9,   # MPI through shared host memory on one node
    "nvlink": 200e9,    # H100 SXM NVLink 4: 450 GB/s per direction peak; ~200 GB/s effective for halo messages
    "lat_host": 50e-6,  # per exchange, host-staged (device sync + MPI alltoall + Python)
    "lat_gpu": 15e-6,   # per exchange, GPU-direct
}


def decompose(pset, n_ranks, thin=False):
    """Per-rank counts of the decomposition at the scene's initial state (thin: a ghost layer of one support radius
    plus the motion margin, for model (c))."""
    cfg = pass_config(pset)
    walls = np.isin(pset.kind, WALL_KINDS)
    moving = ~walls  # fluid and open-boundary buffers: owned by one rank, ghosts elsewhere
    W = halo_width(cfg, pset, has_walls=bool(np.any(walls)))
    if thin:
        W = 2.0 * pset.h + 2.0 * step_displacement_bound(pset)
    axis = decomposition_axis(pset)
    edges = histogram_edges(pset, axis)
    xa = pset.x[:, axis].astype(np.float64)
    hist = local_histogram(xa[pset.kind == Kind.FLUID], edges)
    slabs = balanced_slabs(hist, edges, n_ranks, axis, 2.0 * pset.h, pset.dx)
    owner = slabs.owner(xa)
    lo_f, hi_f = float(xa[moving].min()), float(xa[moving].max()) + pset.dx
    rows = []
    for r in range(n_ranks):
        ext = slabs.in_extended(xa, r, W)
        lo, hi = slabs.extent(r)
        rows.append({"owned": int(np.count_nonzero(moving & (owner == r))),
                     "ghost": int(np.count_nonzero(moving & ext & (owner != r))),
                     "wall": int(np.count_nonzero(walls & ext)),
                     "thickness": min(hi, hi_f) - max(lo, lo_f)})
    return {"halo_width": W, "axis": "xyz"[axis], "R": 2.0 * pset.h, "ranks": rows}


def step_time(rows, n_fluid, n_wall, S, stages, variant, exchanges_per_stage=1):
    t1 = n_fluid / S
    out = []
    for r in rows:
        comp = (r["owned"] + r["ghost"] + KAPPA * r["wall"]) / (n_fluid + KAPPA * n_wall) * t1
        g = r["ghost"]
        if variant == "host":
            per_stage = (r["owned"] * B_STAGE + g * B_STAGE) / LINKS["pcie"] + g * B_STAGE / LINKS["host_mpi"]
            per_step = ((r["owned"] * B_STAGE + (r["owned"] + g + r["wall"]) * B_RECORD) / LINKS["pcie"]
                        + g * B_RECORD / LINKS["host_mpi"])
            lat = LINKS["lat_host"]
        else:
            per_stage = exchanges_per_stage * (g * B_STAGE / LINKS["nvlink"] + LINKS["lat_gpu"])
            per_step = g * B_RECORD / LINKS["nvlink"]
            lat = LINKS["lat_gpu"]
        comm = stages * per_stage + per_step + lat + (stages * lat if variant == "host" else 0.0)
        out.append((comp, comm))
    worst = max(c + m for c, m in out)
    return t1, worst, max(c for c, _ in out), max(m for _, m in out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", action="append", help="scene (repeatable; default dam_break_3d and davinci_jet)")
    ap.add_argument("--resolutions", type=int, nargs="+", help="resolutions (default: 20 40 80 / 10 20 30)")
    ap.add_argument("--ranks", type=int, nargs="+", default=[2, 4, 8])
    ap.add_argument("--throughput", type=float, default=1.7e7, help="one-GPU fluid particle-steps/s (H100)")
    ap.add_argument("--out", default=os.path.join("benchmarks", "results", "mpi_halo_model.json"))
    args = ap.parse_args(argv)
    scenes = args.scene or ["dam_break_3d", "davinci_jet"]
    default_res = {"dam_break_3d": [20, 40, 80], "davinci_jet": [10, 20, 30]}
    results = []
    print("| scene | res | N fluid | N wall | ranks | slab thickness min [m] | halo W [m] (W/dx) | ghosts/owned max |"
          " t1 [ms] | E (a) host-staged | E (b) NVLink | E (c) thin halo, NVLink |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in scenes:
        for res in args.resolutions or default_res.get(name, [20]):
            t0 = time.perf_counter()
            pset = scenes.load(name, resolution=res).build()
            n_wall = int(np.count_nonzero(np.isin(pset.kind, WALL_KINDS)))
            n_fluid = int(pset.n - n_wall)
            stages = len(RK_TABLES[pset.model.integrator][0])
            for P in args.ranks:
                try:
                    d = decompose(pset, P)
                except ConfigError as e:
                    print(f"| {name} | {res} | {n_fluid} | {n_wall} | {P} | too thin: {str(e)[:60]}... |")
                    continue
                rows = d["ranks"]
                t1, th, _, _ = step_time(rows, n_fluid, n_wall, args.throughput, stages, "host")
                _, tg, comp, comm = step_time(rows, n_fluid, n_wall, args.throughput, stages, "gpu")
                thin = decompose(pset, P, thin=True)
                n_ex = chained_neighbour_passes(pass_config(pset), n_wall > 0) + 1
                _, tt, _, _ = step_time(thin["ranks"], n_fluid, n_wall, args.throughput, stages, "gpu", n_ex)
                e_host, e_gpu, e_thin = t1 / (P * th), t1 / (P * tg), t1 / (P * tt)
                ratio = max(r["ghost"] / max(r["owned"], 1) for r in rows)
                thick = min(r["thickness"] for r in rows)
                print(f"| {name} | {res} | {n_fluid} | {n_wall} | {P} | {thick:.3f} | {d['halo_width']:.3f} "
                      f"({d['halo_width'] / pset.dx:.0f}) | {ratio:.2f} | {1e3 * t1:.2f} | {e_host:.2f} | {e_gpu:.2f} | "
                      f"{e_thin:.2f} |")
                results.append({"scene": name, "resolution": res, "n_fluid": n_fluid, "n_wall": n_wall, "ranks": P,
                                "dx": pset.dx, **d, "t1_s": t1, "t_host_s": th, "t_gpu_s": tg,
                                "E_host": e_host, "E_gpu": e_gpu, "E_thin": e_thin, "ghost_over_owned_max": ratio,
                                "thin_halo_width": thin["halo_width"], "thin_ranks": thin["ranks"]})
            print(f"  ({name} res {res}: built and counted in {time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out + ".tmp", "w") as f:
        json.dump({"throughput": args.throughput, "kappa_wall": KAPPA, "links": LINKS, "results": results}, f,
                  indent=1)
    os.replace(args.out + ".tmp", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
