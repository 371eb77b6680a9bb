"""Per-particle vortex diagnostics of a Solver's current state (kernels/diagnostics.py): G, omega, Q, ||D||.

Used by Simulation.snapshot (the Q, vorticity and velocity_gradient fields of every snapshot) and by `warp-sph post`
(recomputed from HDF5 files), so it sits in the core, below the renderer."""
from __future__ import annotations

import numpy as np
import warp as wp

from warp_sph.device import resolve_device
from warp_sph.kernels.diagnostics import diagnostics_kernel, launch_diagnostics
from warp_sph.kernels.enums import Kind, SurfaceClass
from warp_sph.snapshot import particleset_from_snapshot
from warp_sph.solver import Solver


def particle_diagnostics(solver) -> dict:
    """Renormalised velocity gradient G (mat33), vorticity omega (vec3), Q [1/s^2] and ||D|| = sqrt(2 D:D) [1/s] of
    every particle (0 at walls), as device arrays in the solver's current particle order.

    Needs the wall extrapolation and the hash grid of the current positions (Solver.refresh or any evaluate)."""
    n, dev = solver.n, solver.device
    cfg = solver.cfg
    out = {"G": wp.empty(n, dtype=wp.mat33, device=dev), "omega": wp.empty(n, dtype=wp.vec3, device=dev),
           "Q": wp.empty(n, dtype=float, device=dev), "norm_D": wp.empty(n, dtype=float, device=dev)}
    launch_diagnostics(diagnostics_kernel(cfg.dim, cfg.periodic, cfg.multiphase), n, solver.grid.id,
                       solver.particles, solver.prm, out["G"], out["omega"], out["Q"], out["norm_D"], device=dev)
    return out


def snapshot_diagnostics(solver, order) -> dict:
    """particle_diagnostics as numpy arrays in snapshot (id) order, with the snapshot's field names:
    Q (N,), vorticity (N, 3), velocity_gradient (N, dim, dim), G[a, b] = du_a/dx_b."""
    d = particle_diagnostics(solver)
    dim = solver.cfg.dim
    return {"Q": d["Q"].numpy()[order], "vorticity": d["omega"].numpy()[order],
            "velocity_gradient": d["G"].numpy()[order][:, :dim, :dim].copy()}


def solver_for_snapshot(snap: dict, device):
    """A Solver holding a snapshot's state with its derived fields refreshed (for post-processing HDF5 files)."""
    dev = resolve_device(device) if isinstance(device, str) else device
    pset = particleset_from_snapshot(snap)
    with wp.ScopedDevice(dev):
        solver = Solver(pset, dev)
        solver.refresh()
    return solver


def diagnostics_from_snapshot(snap: dict, device="cpu") -> dict:
    """Q, vorticity and velocity_gradient of an HDF5 snapshot's state, recomputed (numpy, snapshot order)."""
    solver = solver_for_snapshot(snap, device)
    return snapshot_diagnostics(solver, np.arange(solver.n))


def free_surface_flag(snap: dict) -> np.ndarray:
    """1 for fluid particles of the free-surface class (surface or splash, kernels/shifting.py), else 0."""
    fs = np.asarray(snap["free_surface"])
    surface = (fs == SurfaceClass.SURFACE) | (fs == SurfaceClass.SPLASH)
    return surface.astype(np.int32) * (np.asarray(snap["kind"]) == Kind.FLUID)
