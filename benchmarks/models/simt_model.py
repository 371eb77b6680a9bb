"""Model of the heavy passes' SIMT efficiency on a GPU, measured from the real particle order (the roofline of docs/performance.md).

    python benchmarks/models/simt_model.py [--resolution 48] [--warp 32] [--cell-factor 1.0]

Builds `dam_break_3d`, reorders the particles as the solver does (fluid first, hash-grid cell order), then for
every fluid particle lists the hash-grid candidates its query returns, in query order, and which of them lie
within the support radius.  A warp of 32 consecutive fluid threads runs the candidate loop in lockstep:
  loop efficiency  = sum of candidates / (32 x sum over warps of the longest candidate list)
  pair efficiency  = sum of neighbours / (32 x number of lockstep iterations where any thread has a neighbour)
  useful fraction  = neighbours / (32 x lockstep iterations): the share of thread-iterations doing pair work.
Runs on the CPU backend (the order and the query are the same as on CUDA).
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
import warp as wp

import warp_sph as ws
from warp_sph import scenes

# forward-only kernels, as the package's own (a module option; wp.config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.kernel
def candidate_flags(grid: wp.uint64, x: wp.array(dtype=wp.vec3), R: float, kmax: int,
                    flags: wp.array2d(dtype=wp.int8), count: wp.array(dtype=wp.int32)):
    i = wp.tid()
    xi = x[i]
    q = wp.hash_grid_query(grid, xi, R)
    j = int(0)
    k = int(0)
    while wp.hash_grid_query_next(q, j):
        if k < kmax:
            f = wp.int8(1)
            if wp.length(x[j] - xi) < R:
                f = wp.int8(2)
            flags[i, k] = f
        k += 1
    count[i] = k


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--resolution", type=int, default=48)
    ap.add_argument("--warp", type=int, default=32)
    ap.add_argument("--cell-factor", type=float, default=1.0)
    a = ap.parse_args(argv)
    scene = scenes.load("dam_break_3d", resolution=a.resolution)
    sim = ws.Simulation(scene, device="cpu", quiet=True, check_every=1,
                        performance=ws.Performance(reorder_every=1, grid_cell_factor=a.cell_factor))
    sim.advance(1)  # one step, then the reorder at the check
    s = sim.solver
    s.launch_grid()
    nf = sim.pset.n_fluid
    assert np.all(s.state.kind.numpy()[:nf] == ws.Kind.FLUID), "fluid-first order expected after the reorder"
    kmax = 2048
    flags = wp.zeros((s.n, kmax), dtype=wp.int8, device="cpu")
    count = wp.zeros(s.n, dtype=wp.int32, device="cpu")
    wp.launch(candidate_flags, s.n, [s.grid.id, s.state.x, float(s.prm.R), kmax, flags, count], device="cpu")
    F = flags.numpy()[:nf]
    C = count.numpy()[:nf]
    if C.max() > kmax:
        raise SystemExit(f"raise kmax: {C.max()} candidates")
    W = a.warp
    nw = nf // W
    F = F[: nw * W].reshape(nw, W, kmax)
    C = C[: nw * W].reshape(nw, W)
    nb = (F == 2)
    lock_iters = C.max(axis=1).sum()
    any_pair_iters = nb.any(axis=1).sum()
    neighbours = nb.sum()
    cand = C.sum()
    print(f"dam_break_3d resolution {a.resolution}: {nf:,d} fluid particles, cell factor {a.cell_factor}, warp {W}")
    print(f"  candidates per particle {cand / (nw * W):.1f}, neighbours {neighbours / (nw * W):.1f} "
          f"({cand / neighbours:.2f} candidates per neighbour)")
    print(f"  loop efficiency  {cand / (W * lock_iters):.3f}")
    print(f"  pair efficiency  {neighbours / (W * any_pair_iters):.3f}  "
          f"(iterations with pair work: {any_pair_iters / lock_iters:.3f} of the lockstep loop)")
    print(f"  useful fraction  {neighbours / (W * lock_iters):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
