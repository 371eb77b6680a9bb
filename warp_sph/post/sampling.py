"""Particle -> grid sampling (SPH interpolation of a snapshot's fields on grid nodes and points; kernels/post.py).

Physics of post-processing, below the renderer: iso-surfaces (render/iso.py), slices (render/slices.py) and the FTLE
iso-surface (render/ftle_surfaces.py) draw from these samples.  Fields at a node x: Q and |u| Shepard-normalised,
sum_j f_j W V_j / sum_j W V_j (0 where sum_j W V_j < 1/2, i.e. outside the fluid), and the colour function
c = sum_water W V / max(sum W V, 1): the water fraction inside the fluid, the plain kernel sum at a free surface
(c = 1/2 there).  Periodic axes: the particles' images within one support of a periodic face complete the sums.
"""
from __future__ import annotations

import math

import numpy as np
import warp as wp

from warp_sph.kernels.enums import Kind
from warp_sph.kernels.kernel_fn import wendland_c2_alpha
from warp_sph.kernels.post import sample_grid, sample_points
from warp_sph.neighbour_grid import grid_dims


def _vec3(snap: dict, key: str) -> np.ndarray:
    """A snapshot's per-axis attribute (period, domain_lo) as 3 components, zeros where absent (2D, old files)."""
    a = np.ravel(np.asarray(snap.get(key, ()), np.float64))[:3]
    return np.concatenate([a, np.zeros(3 - len(a))])


def periodic_images(snap: dict, x: np.ndarray, reach: float):
    """(index, x') of the particles x (N, 3) and of their periodic images within `reach` of each periodic face of the
    snapshot's domain (attribute period > 0 along that axis): x'[k] = x[index[k]] + shift.  Without them a field
    sampled near a periodic face sees only half a kernel there (a gap in a slice, a cut Q or free surface)."""
    x = np.asarray(x, np.float64).reshape(-1, 3)
    index = np.arange(len(x))
    period, lo = _vec3(snap, "period"), _vec3(snap, "domain_lo")
    for a in np.nonzero(period > 0.0)[0]:
        rel = x[:, a] - lo[a]
        near_lo, near_hi = rel < reach, rel > period[a] - reach
        shift = np.zeros(3)
        shift[a] = period[a]
        x = np.concatenate([x, x[near_lo] + shift, x[near_hi] - shift])
        index = np.concatenate([index, index[near_lo], index[near_hi]])
    return index, x


def periodic_box(snap: dict, lo: np.ndarray, hi: np.ndarray):
    """(lo, hi) with the periodic axes set to the domain's [domain_lo, domain_lo + period]: sample one period."""
    lo, hi = np.array(lo, np.float64), np.array(hi, np.float64)
    period, dlo = _vec3(snap, "period"), _vec3(snap, "domain_lo")
    per = period > 0.0
    lo[per], hi[per] = dlo[per], dlo[per] + period[per]
    return lo, hi


def fluid_images(snap: dict):
    """(index, x, V, v) of a snapshot's fluid particles and their periodic images within one support radius 2h of
    the periodic faces: index into the fluid particles, positions (M, 3), volumes m / rho, velocities."""
    f = np.asarray(snap["kind"]) == Kind.FLUID
    k, x = periodic_images(snap, np.asarray(snap["x_full"], np.float32)[f], 2.0 * float(snap["h"]))
    vol = (np.asarray(snap["mass"], np.float64) / np.asarray(snap["rho"], np.float64))[f][k]
    return k, x, vol, np.asarray(snap["v"], np.float32)[f][k]


class ParticleField:
    """Particles (3D) carrying volume V, Q, |u| and a water flag, with a hash grid for sampling them."""

    def __init__(self, x, vol, h, device, Q=None, speed=None, water=None):
        x = np.ascontiguousarray(x, np.float32).reshape(-1, 3)
        n = len(x)
        self.n, self.h, self.device = n, float(h), device
        self.R = 2.0 * self.h
        self.alpha = wendland_c2_alpha(3, self.h)
        zeros = np.zeros(n, np.float32)
        a = lambda arr, dt: wp.array(np.ascontiguousarray(arr), dtype=dt, device=device)  # noqa: E731
        self.x = a(x, wp.vec3)
        self.vol = a(np.broadcast_to(np.asarray(vol, np.float32), (n,)), float)
        self.Q = a(zeros if Q is None else np.asarray(Q, np.float32), float)
        self.speed = a(zeros if speed is None else np.asarray(speed, np.float32), float)
        self.water = a(np.ones(n, np.int32) if water is None else np.asarray(water, np.int32), wp.int32)
        if n:
            self.lo = x.min(axis=0).astype(np.float64) - self.R
            self.hi = x.max(axis=0).astype(np.float64) + self.R
        else:
            self.lo = self.hi = np.zeros(3)
        cell = self.R * 1.0001
        self.grid = wp.HashGrid(*grid_dims(self.lo, self.hi, cell, 3, max(n, 1)), device=device)
        if n:
            self.grid.build(self.x, cell)

    def _inputs(self):
        return [self.grid.id, self.x, self.vol, self.Q, self.speed, self.water, self.h, self.alpha, self.R]

    def node_counts(self, spacing):
        return tuple(int(math.ceil((self.hi[a] - self.lo[a]) / spacing)) + 1 for a in range(3))

    def speed_at(self, pts: np.ndarray) -> np.ndarray:
        if len(pts) == 0:
            return np.zeros(0, np.float32)
        p = wp.array(np.ascontiguousarray(pts, np.float32), dtype=wp.vec3, device=self.device)
        out = wp.empty(len(pts), dtype=float, device=self.device)
        wp.launch(sample_points, len(pts), self._inputs() + [p, out], device=self.device)
        return out.numpy()

    def sample_slab(self, lower, spacing, i0, fields):
        """Sample Q, |u| and the colour on the (n_i, ny, nz) nodes lower + (i0 + i, j, k) spacing into the device
        arrays fields["Q"], fields["speed"], fields["colour"] (nodes counted from the global lower corner, so that
        two slabs sharing a node plane get bitwise equal values there)."""
        wp.launch(sample_grid, fields["Q"].shape, self._inputs() + [lower, spacing, i0, fields["Q"], fields["speed"],
                                                                   fields["colour"]], device=self.device)


def fluid_field(snap: dict, Q=None, device="cpu") -> ParticleField:
    """ParticleField of a snapshot's fluid particles (3D): V = m / rho, |u|, Q (snapshot's or given), water = phase 0."""
    f = np.asarray(snap["kind"]) == Kind.FLUID
    k, x, vol, v = fluid_images(snap)
    if Q is None:
        Q = snap["Q"] if "Q" in snap else np.zeros(len(f), np.float32)
    q = np.asarray(Q, np.float32)[f][k]
    water = (np.asarray(snap["phase"]) == 0)[f][k]
    pf = ParticleField(x, vol, float(snap["h"]), device, Q=q, speed=np.linalg.norm(v, axis=1), water=water)
    if len(x):  # the grid spans one period along the periodic axes (the images only complete the kernel sums)
        pf.lo, pf.hi = periodic_box(snap, pf.lo, pf.hi)
    return pf


