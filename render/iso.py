"""Grid sampling of particle fields and iso-surfaces (Warp's marching cubes, warp.geometry.IsoSurfaceMarchingCubes,
which is plain Warp kernels and runs on the CPU backend as well as on CUDA).

The grid covers the particles' bounding box padded by the kernel support and is processed in slabs along x of at
most `max_nodes` nodes (one shared node plane between neighbouring slabs), so that a large run fits in memory; the
vertices on a shared plane are welded, so the mesh is the one a single block would give.

Fields at a node x (kernels/post.py): Q and |u| Shepard-normalised, sum_j f_j W V_j / sum_j W V_j (0 where
sum_j W V_j < 1/2, i.e. outside the fluid), and the colour function c = sum_water W V / max(sum W V, 1): the water
fraction inside the fluid, the plain kernel sum at a free surface (c = 1/2 there).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp
import warp.geometry

from warp_sph.kernels.kernel_fn import wendland_c2_alpha
from warp_sph.kernels.post import sample_grid, sample_points
from warp_sph.neighbours import grid_dims

MAX_NODES = 1 << 24  # nodes per slab (3 float fields + marching-cubes scratch ~ 60 B/node: ~1 GB)


@dataclass
class IsoMesh:
    """A triangle mesh (outward-facing, counter-clockwise) with |u| at its vertices."""

    points: np.ndarray  # (nv, 3) float32 [m]
    faces: np.ndarray  # (nt, 3) int32
    speed: np.ndarray  # (nv,) float32 [m/s]

    @property
    def n_faces(self):
        return len(self.faces)

    def volume(self) -> float:
        """Enclosed volume (divergence theorem; positive for outward-facing triangles)."""
        if len(self.faces) == 0:
            return 0.0
        p = self.points.astype(np.float64)
        a, b, c = p[self.faces[:, 0]], p[self.faces[:, 1]], p[self.faces[:, 2]]
        return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)

    def boundary_edge_count(self) -> int:
        """Edges not shared by exactly two triangles (0 for a closed manifold mesh)."""
        if len(self.faces) == 0:
            return 0
        e = np.concatenate([self.faces[:, [0, 1]], self.faces[:, [1, 2]], self.faces[:, [2, 0]]])
        e = np.sort(e, axis=1)
        _, counts = np.unique(e, axis=0, return_counts=True)
        return int(np.count_nonzero(counts != 2))


def empty_mesh() -> IsoMesh:
    return IsoMesh(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), np.zeros(0, np.float32))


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
    f = np.asarray(snap["kind"]) == 0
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

    def iso_surfaces(self, spacing, levels: dict, max_nodes=MAX_NODES) -> dict:
        """Iso-surfaces {name: IsoMesh} for levels {name: (field, value)}, field one of "Q", "speed", "colour".

        spacing: grid spacing [m]; max_nodes: nodes per slab (memory bound)."""
        if self.n == 0:
            return {k: empty_mesh() for k in levels}
        spacing = float(spacing)
        nx, ny, nz = self.node_counts(spacing)
        ns = max(2, min(nx, int(max_nodes) // max(1, ny * nz)))
        parts = {k: ([], [], []) for k in levels}  # verts, faces, seam planes
        dev = self.device
        lower = wp.vec3(*self.lo.astype(np.float32))
        i0 = 0
        fields = None
        while True:
            n_i = min(ns, nx - i0)
            if n_i < 2:
                break
            if fields is None or fields["Q"].shape[0] != n_i:
                fields = {k: wp.empty((n_i, ny, nz), dtype=float, device=dev) for k in ("Q", "speed", "colour")}
            # nodes from the global lower corner (sample_grid), so that a shared plane gets bitwise equal values
            lo_slab = wp.vec3(float(np.float32(self.lo[0]) + np.float32(i0 * spacing)), lower[1], lower[2])
            wp.launch(sample_grid, (n_i, ny, nz), self._inputs() + [lower, spacing, i0, fields["Q"], fields["speed"],
                                                                   fields["colour"]], device=dev)
            up = (lo_slab[0] + (n_i - 1) * spacing, lower[1] + (ny - 1) * spacing, lower[2] + (nz - 1) * spacing)
            for name, (field, value) in levels.items():
                verts, tris = warp.geometry.IsoSurfaceMarchingCubes.extract(fields[field], float(value),
                                                                            lower=lo_slab, upper=wp.vec3(*up))
                v, t = verts.numpy(), tris.numpy().reshape(-1, 3)
                pv, pt, seams = parts[name]
                base = sum(len(a) for a in pv)
                pv.append(v)
                pt.append(t[:, ::-1] + base)  # Warp winds counter-clockwise seen from field < value: flip
                seams.append(up[0])
            i0 += n_i - 1
            if i0 >= nx - 1:
                break
        out = {}
        for name, (pv, pt, seams) in parts.items():
            pts = np.concatenate(pv) if pv else np.zeros((0, 3), np.float32)
            faces = np.concatenate(pt) if pt else np.zeros((0, 3), np.int32)
            pts, faces = _weld_seams(pts, faces, seams[:-1], spacing)
            out[name] = IsoMesh(pts, faces.astype(np.int32), self.speed_at(pts))
        return out


def _weld_seams(pts, faces, seam_x, spacing):
    """Merge the duplicate vertices that two slabs produce on their shared node plane (equal y, z bits)."""
    if len(pts) == 0:
        return pts, faces
    remap = np.arange(len(pts))
    for sx in seam_x:
        idx = np.nonzero(np.abs(pts[:, 0] - sx) < 1.0e-3 * spacing)[0]
        if len(idx) < 2:
            continue
        keys = np.ascontiguousarray(pts[idx, 1:]).view(np.uint64).ravel()  # y, z float32 bits as one key
        _, first, inv = np.unique(keys, return_index=True, return_inverse=True)
        remap[idx] = idx[first[inv]]
    faces = remap[faces]
    ok = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    faces = faces[ok]
    used, new = np.unique(faces, return_inverse=True)
    return pts[used], new.reshape(-1, 3).astype(np.int32)


def fluid_field(snap: dict, Q=None, device="cpu") -> ParticleField:
    """ParticleField of a snapshot's fluid particles (3D): V = m / rho, |u|, Q (snapshot's or given), water = phase 0."""
    f = np.asarray(snap["kind"]) == 0
    k, x, vol, v = fluid_images(snap)
    if Q is None:
        Q = snap["Q"] if "Q" in snap else np.zeros(len(f), np.float32)
    q = np.asarray(Q, np.float32)[f][k]
    water = (np.asarray(snap["phase"]) == 0)[f][k]
    pf = ParticleField(x, vol, float(snap["h"]), device, Q=q, speed=np.linalg.norm(v, axis=1), water=water)
    if len(x):  # the grid spans one period along the periodic axes (the images only complete the kernel sums)
        pf.lo, pf.hi = periodic_box(snap, pf.lo, pf.hi)
    return pf


def snapshot_surfaces(snap: dict, q_iso=200.0, spacing=None, device="cpu", max_nodes=MAX_NODES) -> dict:
    """{"Q": IsoMesh of Q = q_iso, "free_surface": IsoMesh of colour = 1/2} of a 3D snapshot (grid spacing dx)."""
    pf = fluid_field(snap, device=device)
    sp = float(snap["dx"]) if spacing is None else float(spacing)
    return pf.iso_surfaces(sp, {"Q": ("Q", q_iso), "free_surface": ("colour", 0.5)}, max_nodes=max_nodes)


def wall_mesh(snap: dict, spacing=None, device="cpu", max_nodes=MAX_NODES) -> IsoMesh:
    """The shell of the wall particles: colour = 1/2 of sum_wall W dx^3 (a closed surface around each wall layer)."""
    k = np.asarray(snap["kind"])
    w = (k == 1) | (k == 2)
    dx = float(snap["dx"])
    pf = ParticleField(np.asarray(snap["x_full"], np.float32)[w], dx**3, float(snap["h"]), device)
    return pf.iso_surfaces(dx if spacing is None else spacing, {"walls": ("colour", 0.5)}, max_nodes)["walls"]
