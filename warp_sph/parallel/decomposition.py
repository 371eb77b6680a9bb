"""Slab decomposition along one axis: the slab boundaries sit at particle-count quantiles of the fluid,
and the ghost layer (halo) is as wide as the chain of neighbour passes of one stage reaches, plus the motion of one
step.  Pure numpy: the histogram of particle counts is summed over the ranks by the caller (halo.Halo)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

AXES = "xyz"


def decomposition_axis(pset) -> int:
    """The longest non-periodic axis of the domain (a periodic axis would need wrapped slabs)."""
    ext = np.asarray(pset.domain_hi, float) - np.asarray(pset.domain_lo, float)
    axes = [a for a in range(pset.dim) if not pset.period[a] > 0]
    if not axes:
        raise ConfigError(f"scene {pset.name!r}: every axis is periodic; the MPI slab decomposition needs one "
                          "non-periodic axis")
    return max(axes, key=lambda a: ext[a])


def chained_neighbour_passes(cfg, has_walls: bool) -> int:
    """How many neighbour passes of one stage feed each other (kernels/passes.py, Solver.evaluate): a particle's
    right-hand side depends on particles this many support radii away.
      walls       wall p, v_ext from the fluid within R                                 (+1 with walls)
      gradients   lambda, normal, <grad rho>, ||D||, du* from neighbours (walls' p, v_ext) (+1)
      free surface: the class uses the own lambda/normal and the neighbours' positions   (+0)
      vicinity    mark_vicinity / shift: the neighbours' free-surface class              (+1 with PST + free surface)
      rhs         the neighbours' <grad rho>, ||D||, du, lambda; its own class (the band)  (+1)
    Open boundaries (refused under MPI for now; counted for the halo model): the outlet buffer takes u from the fluid
    at its mirror points before the walls pass (+1)."""
    n = 1 + 1  # gradients, rhs
    if getattr(cfg, "open_boundaries", False):
        n += 1
    if has_walls:
        n += 1
    if cfg.pst and cfg.free_surface:
        n += 1
    return n


def step_displacement_bound(pset) -> float:
    """Bound on how far a particle moves in one step: with the adaptive step dt <= cfl_acoustic h / (c0 + |u|max),
    dt |u| < cfl_acoustic h.  A fixed dt has no such bound: then dt (10 U_max) is used (U_max ~ the flow's speed scale;
    the halo checks the measured displacement after every step either way)."""
    m = pset.model
    d = m.cfl_acoustic * pset.h
    if m.dt is not None and m.dt > 0:
        d = max(d, m.dt * 10.0 * m.U_max)
    return float(d)


def halo_width(cfg, pset, has_walls: bool) -> float:
    """Ghost-layer width W = (chained neighbour passes) R + 2 (motion in one step): the ghosts are chosen at the start
    of a step and must cover every particle within the chain's reach of an owned particle at every stage, while both
    move by up to the displacement bound."""
    R = 2.0 * pset.h
    return chained_neighbour_passes(cfg, has_walls) * R + 2.0 * step_displacement_bound(pset)


@dataclass
class Slabs:
    """n_ranks slabs along `axis`: slab r = [bounds[r-1], bounds[r]) with bounds[-1] = -inf, bounds[n-1] = +inf."""

    axis: int
    bounds: np.ndarray  # the n_ranks - 1 interior boundaries, ascending

    @property
    def n_ranks(self) -> int:
        return len(self.bounds) + 1

    def owner(self, x_axis: np.ndarray) -> np.ndarray:
        return np.searchsorted(self.bounds, x_axis, side="right").astype(np.int32)

    def extent(self, r: int):
        lo = -math.inf if r == 0 else float(self.bounds[r - 1])
        hi = math.inf if r == self.n_ranks - 1 else float(self.bounds[r])
        return lo, hi

    def in_extended(self, x_axis: np.ndarray, r: int, width: float) -> np.ndarray:
        """Inside slab r widened by `width` on both sides (the ghosts and walls rank r holds)."""
        lo, hi = self.extent(r)
        return (x_axis >= lo - width) & (x_axis < hi + width)


def histogram_edges(pset, axis: int) -> np.ndarray:
    """Bins of dx/2 along the axis over the domain: the resolution of the load balance."""
    lo, hi = float(pset.domain_lo[axis]), float(pset.domain_hi[axis])
    n = int(min(max(1, math.ceil((hi - lo) / (0.5 * pset.dx))), 1 << 20))
    return np.linspace(lo, hi, n + 1)


def local_histogram(x_axis: np.ndarray, edges: np.ndarray) -> np.ndarray:
    idx = np.clip(np.searchsorted(edges, x_axis, side="right") - 1, 0, len(edges) - 2)
    return np.bincount(idx, minlength=len(edges) - 1).astype(np.int64)


def balanced_slabs(hist: np.ndarray, edges: np.ndarray, n_ranks: int, axis: int, R: float, dx: float) -> Slabs:
    """Slab boundaries at the count quantiles r N / n_ranks of the (global) fluid histogram.  ConfigError (naming the
    number of ranks) when a slab would hold no fluid or fluid thinner than one support radius R: a subdomain that is
    all halo (then fewer ranks, or a finer resolution, are the remedy)."""
    total = int(hist.sum())
    cum = np.cumsum(hist)
    bounds = []
    for r in range(1, n_ranks):
        k = int(np.searchsorted(cum, r * total / n_ranks, side="left"))
        bounds.append(edges[min(k + 1, len(edges) - 1)])
    slabs = Slabs(axis, np.asarray(bounds, np.float64))
    # fluid thickness of every slab: from its first to its last occupied bin, each particle layer counted dx thick
    centres = 0.5 * (edges[:-1] + edges[1:])
    owner = slabs.owner(centres)
    occupied = hist > 0
    binw = float(edges[1] - edges[0])

    def thickness(bins):
        return float(edges[bins[-1] + 1] - edges[bins[0]]) - binw + dx if len(bins) else 0.0
    extent = thickness(np.nonzero(occupied)[0])
    max_ranks = max(1, int(extent // R))
    for r in range(n_ranks):
        count = int(hist[owner == r].sum())
        thick = thickness(np.nonzero((owner == r) & occupied)[0])
        if count == 0 or thick < R * (1.0 - 1e-6):
            raise ConfigError(
                f"ranks: {n_ranks} MPI ranks cut the fluid ({total} particles, {extent:.4g} m along "
                f"{AXES[axis]}) into slabs of equal particle count, and slab {r} would hold {count} particles "
                f"{thick:.4g} m thick, less than one support radius R = {R:.4g} m; use at most {max_ranks} ranks "
                "(mpiexec -n) or a finer --resolution")
    return slabs
