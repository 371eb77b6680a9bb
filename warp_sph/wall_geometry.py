"""Dummy wall particles (Adami 2012): the wall boxes and wall particles a Scene is given (WallBox, WallPoints), the
layers of lattice points lining a box from outside, and the particles' kinds, velocities and mirror vectors
(the offset to the mirror image through the wall surface, used for the no-slip velocity: docs/model.md#no-slip)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from warp_sph.kernels.enums import Kind

from .errors import ConfigError
from .lattice import lattice_box
from .scene_inputs import eval_field

FACES = ("-x", "+x", "-y", "+y", "-z", "+z")


@dataclass(frozen=True)
class WallBox:
    """Wall layers lining [lo, hi] from outside on `faces`; layers None: as many as the support radius needs."""

    lo: np.ndarray
    hi: np.ndarray
    layers: int | None
    kind: int
    faces: list
    velocity: object  # None, a vector or f(X)


@dataclass(frozen=True)
class WallPoints:
    """Wall particles placed one by one; mirror: their (N, 3) offsets to their mirror images, or None."""

    x: np.ndarray
    kind: int
    velocity: object
    mirror: object


def slip_kind(slip):
    if slip in ("free", "free-slip", "free_slip"):
        return Kind.WALL_FREE_SLIP
    if slip in ("no-slip", "noslip", "no_slip"):
        return Kind.WALL_NO_SLIP
    raise ConfigError(f"slip must be 'free' or 'no-slip', got {slip!r}")


def box_faces(faces, dim, gravity) -> list:
    """The faces of a wall box: "tank" (every face but the top, the one against gravity), "all", or a list."""
    if faces == "all":
        return list(FACES[: 2 * dim])
    if faces == "tank":
        fl = list(FACES[: 2 * dim])
        if np.any(gravity):
            a = int(np.argmax(np.abs(gravity)))
            fl.remove(("+" if gravity[a] < 0 else "-") + "xyz"[a])
        return fl
    fl = list(faces)
    bad = [f for f in fl if f not in FACES[: 2 * dim]]
    if bad:
        raise ConfigError(f"add_wall_box faces: unknown face(s) {bad}; use {list(FACES[:2*dim])}")
    return fl


def boxes(walls) -> list:
    return [w for w in walls if isinstance(w, WallBox)]


def wall_layers(lo, hi, n, faces, dx, dim, periodic):
    """The lattice points of n layers outside [lo, hi] on `faces` (none along periodic axes)."""
    elo, ehi = lo.copy(), hi.copy()
    for a in range(dim):
        if periodic[a]:
            continue
        if f"-{'xyz'[a]}" in faces:
            elo[a] -= n * dx
        if f"+{'xyz'[a]}" in faces:
            ehi[a] += n * dx
    pts = lattice_box(elo, ehi, dx, dim)
    keep = np.zeros(len(pts), bool)
    ok = np.ones(len(pts), bool)
    for a in range(dim):
        below = pts[:, a] < lo[a]
        above = pts[:, a] > hi[a]
        keep |= below | above
        if below.any() and f"-{'xyz'[a]}" not in faces:
            ok &= ~below
        if above.any() and f"+{'xyz'[a]}" not in faces:
            ok &= ~above
    return pts[keep & ok]


def wall_shells(walls, n_default, dx, dim, periodic):
    """(wall box lo, hi, face, shell lo, shell hi) of each face of each wall box: the slab its wall layers fill."""
    out = []
    for w in boxes(walls):
        lo, hi, faces = w.lo, w.hi, w.faces
        n = (w.layers if w.layers is not None else n_default) * dx
        elo, ehi = lo.copy(), hi.copy()
        for a in range(dim):
            if not periodic[a]:
                elo[a] -= n if f"-{'xyz'[a]}" in faces else 0.0
                ehi[a] += n if f"+{'xyz'[a]}" in faces else 0.0
        for f in faces:
            a = "xyz".index(f[1])
            if periodic[a]:
                continue
            slo, shi = elo.copy(), ehi.copy()
            if f[0] == "-":
                shi[a] = lo[a]
            else:
                slo[a] = hi[a]
            out.append((lo, hi, f, slo, shi))
    return out


def wall_lattice_count(walls, R, dx, dim) -> int:
    """Lattice points the wall layers of the wall boxes are cut from (what build allocates for them)."""
    n = 0
    for w in boxes(walls):
        ext = (w.hi - w.lo)[:dim] + 2 * (R + dx)
        n += int(np.prod(np.floor(ext / dx + 1e-6)))
    return n + sum(len(w.x) for w in walls if isinstance(w, WallPoints))


def wall_particles(walls, n_default, dx, dim, periodic):
    """(x, kind, velocity, mirror) of all wall particles, in the order the walls were added."""
    wall_x, wall_k, wall_v, wall_m = [], [], [], []
    for w in walls:
        if isinstance(w, WallBox):
            n = w.layers if w.layers is not None else n_default
            pts = wall_layers(w.lo, w.hi, n, w.faces, dx, dim, periodic)
            wall_x.append(pts)
            wall_k.append(np.full(len(pts), w.kind, np.int32))
            wall_v.append(eval_field(w.velocity, pts, 3, "add_wall_box velocity", dim))
            # point reflection through the nearest point of the box surface
            wall_m.append(2.0 * (np.clip(pts, w.lo, w.hi) - pts))
        else:
            pts = w.x
            wall_x.append(pts)
            wall_k.append(np.full(len(pts), w.kind, np.int32))
            wall_v.append(eval_field(w.velocity, pts, 3, "add_wall_particles velocity", dim))
            wall_m.append(eval_field(w.mirror, pts, 3, "add_wall_particles mirror", dim))
    wx = np.concatenate(wall_x) if wall_x else np.zeros((0, 3))
    wk = np.concatenate(wall_k) if wall_k else np.zeros(0, np.int32)
    wv = np.concatenate(wall_v) if wall_v else np.zeros((0, 3))
    wm = np.concatenate(wall_m) if wall_m else np.zeros((0, 3))
    return wx, wk, wv, wm
