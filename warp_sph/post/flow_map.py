"""Finite-time Lyapunov exponent (FTLE) between two snapshots of a run (the paper's third vortex detector
beside Q and |omega|).  The particles are Lagrangian, so the flow map t0 -> t1 is the particles' own motion and its
gradient is an SPH gradient of the positions at t1 over the neighbours at t0 (Sun, Colagrossi, Marrone, Zhang 2016,
CMAME; kernels/ftle.py).

    sigma = ftle_between(snap0, snap1)      # (N0,) float32 [1/s], NaN where undefined

t1 > t0: forward FTLE at t0 (its ridges: repelling structures); t1 < t0: backward FTLE at t0 (attracting
structures); sigma is divided by |t1 - t0| either way.  Snapshots are dicts as returned by
warp_sph.io.hdf5.read_snapshot (or Simulation.snapshot): x_full, mass, rho, kind, id, time, h, dim, and for periodic
runs period, domain_lo, domain_hi.

Particles are matched by `id`.  Defined for the fluid particles of snap0 whose id is present in snap1 as fluid or
outlet particle (the open boundaries add and remove particles); the others get NaN, and so do particles whose
renormalisation matrix M at t0 is near-singular (min eigenvalue < lam_min: isolated droplets).  The neighbours are
those matched particles only.  Periodic axes (attribute period > 0): image queries at t0 and the minimum image of
X_j - X_i at t1, which holds while neighbours at t0 stay within half a period of each other at t1.
"""
from __future__ import annotations

import numpy as np
import warp as wp

from warp_sph.device import resolve_device
from warp_sph.errors import ConfigError
from warp_sph.kernels.enums import Kind
from warp_sph.kernels.ftle import launch_ftle
from warp_sph.kernels.kernel_fn import wendland_c2_alpha
from warp_sph.kernels.params import SPHParams
from warp_sph.neighbour_grid import grid_dims

from .sampling import _vec3

_NEEDED = ("x_full", "mass", "rho", "kind", "id", "time", "h", "dim")


def _check(snap, name):
    if not isinstance(snap, dict):
        raise ConfigError(f"{name} must be a snapshot dict (warp_sph.io.hdf5.read_snapshot), got {type(snap).__name__}")
    missing = [k for k in _NEEDED if k not in snap]
    if missing:
        raise ConfigError(f"{name}: snapshot lacks {', '.join(missing)} (the FTLE matches particles by 'id')")


def match_particles(snap0: dict, snap1: dict):
    """(i0, i1): indices into snap0 and snap1 of the same particles (by id), for the fluid particles of snap0 whose
    id is in snap1 as a fluid or outlet particle."""
    id0, id1 = np.asarray(snap0["id"]), np.asarray(snap1["id"])
    k1 = np.asarray(snap1["kind"])
    cand0 = np.nonzero(np.asarray(snap0["kind"]) == Kind.FLUID)[0]
    live1 = np.nonzero((k1 == Kind.FLUID) | (k1 == Kind.OUTLET))[0]
    order = np.argsort(id1[live1], kind="stable")
    ids_sorted = id1[live1][order]
    pos = np.searchsorted(ids_sorted, id0[cand0])
    pos_c = np.minimum(pos, max(len(ids_sorted) - 1, 0))
    found = (pos < len(ids_sorted)) & (ids_sorted[pos_c] == id0[cand0]) if len(ids_sorted) else np.zeros(len(cand0), bool)
    return cand0[found], live1[order[pos_c[found]]]


def flow_map_gradient(snap0: dict, snap1: dict, device="cpu", lam_min: float = 0.1) -> dict:
    """The flow-map gradient and FTLE of snap0's particles over the window t1 - t0.

    Returns numpy arrays over snap0's particles: F (N0, 3, 3) (dim x dim block meaningful; NaN where undefined),
    sigma (N0,) float32 [1/s] (NaN where undefined), lam_M (N0,) min eigenvalue of M_i at t0 (NaN where unmatched),
    valid (N0,) bool, and window = t1 - t0 [s]."""
    _check(snap0, "snap0")
    _check(snap1, "snap1")
    dim = int(snap0["dim"])
    if dim not in (2, 3) or int(snap1["dim"]) != dim:
        raise ConfigError(f"snap1: dim {snap1['dim']} differs from snap0's {snap0['dim']} (or is not 2 or 3)")
    window = float(snap1["time"]) - float(snap0["time"])
    if not np.isfinite(window) or window == 0.0:
        raise ConfigError(f"snap1: time {snap1['time']} must differ from snap0's time {snap0['time']} (window T = 0)")
    h = float(snap0["h"])
    if not (h > 0.0 and np.isfinite(h)):
        raise ConfigError(f"snap0: h must be a positive length [m], got {snap0['h']!r}")
    if not isinstance(lam_min, (int, float)) or not 0.0 <= lam_min < 1.0:
        raise ConfigError(f"lam_min must be in [0, 1), got {lam_min!r}")
    dev = resolve_device(device) if isinstance(device, str) else device
    i0, i1 = match_particles(snap0, snap1)
    n0 = len(snap0["kind"])
    out = {"F": np.full((n0, 3, 3), np.nan, np.float32), "sigma": np.full(n0, np.nan, np.float32),
           "lam_M": np.full(n0, np.nan, np.float32), "valid": np.zeros(n0, bool), "window": window}
    if len(i0) == 0:
        return out
    x0 = np.ascontiguousarray(np.asarray(snap0["x_full"], np.float32)[i0])
    x1 = np.ascontiguousarray(np.asarray(snap1["x_full"], np.float32)[i1])
    vol = (np.asarray(snap0["mass"], np.float64) / np.asarray(snap0["rho"], np.float64))[i0].astype(np.float32)
    period = _vec3(snap0, "period")
    prm = SPHParams()
    prm.h, prm.R, prm.alpha = h, 2.0 * h, wendland_c2_alpha(dim, h)
    prm.period = wp.vec3(*period)
    prm.box_lo, prm.box_hi = wp.vec3(*_vec3(snap0, "domain_lo")), wp.vec3(*_vec3(snap0, "domain_hi"))
    with wp.ScopedDevice(dev):
        cell = prm.R * 1.0001
        lo, hi = x0.min(axis=0) - prm.R, x0.max(axis=0) + prm.R
        grid = wp.HashGrid(*grid_dims(lo, hi, cell, dim, len(x0)), device=dev)
        xa = wp.array(x0, dtype=wp.vec3, device=dev)
        grid.build(xa, cell)
        F, sigma, lam = launch_ftle(grid, xa, wp.array(x1, dtype=wp.vec3, device=dev),
                                    wp.array(vol, dtype=float, device=dev), prm, window, dim,
                                    bool(np.any(period > 0.0)), lam_min=float(lam_min), device=dev)
        F, sigma, lam = F.numpy(), sigma.numpy(), lam.numpy()
    ok = np.isfinite(sigma)
    F[~ok] = np.nan
    out["F"][i0], out["sigma"][i0], out["lam_M"][i0] = F, sigma, lam
    out["valid"][i0] = ok
    return out


def ftle_between(snap0: dict, snap1: dict, device="cpu", lam_min: float = 0.1) -> np.ndarray:
    """FTLE sigma = ln sqrt(lambda_max(F^T F)) / |t1 - t0| [1/s] of snap0's particles, (N0,) float32, NaN where
    undefined (not fluid at t0, gone at t1, or too few neighbours at t0).  t1 < t0 gives the backward FTLE."""
    return flow_map_gradient(snap0, snap1, device=device, lam_min=lam_min)["sigma"]
