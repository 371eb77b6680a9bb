"""The checks of a scene's geometry and size, before (or while) it is built: a ConfigError for what can only blow up
or cannot fit (overlapping fluid boxes, fluid inside wall layers, a box longer than its periodic length, particles
on one site, more particles than the memory holds, an initial pressure the sound speed cannot carry), a warning for
what is likely a mistake (fluid outside every wall box, a box the lattice fills only in part)."""
from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError
from .wall_geometry import boxes, wall_shells

FILL_WARN = 0.95  # a fluid box filled below this fraction of its volume by the lattice is a warning
HOST_BYTES_PER_PARTICLE = 400  # building a scene: lattice, fields, ParticleSet arrays (float64 on the way)
DEVICE_BYTES_PER_PARTICLE = 400  # the solver's state and scratch arrays, the hash grid (a bound; 2D needs less)


@dataclass(frozen=True)
class Layout:
    """What the geometry checks read of a Scene: its name, dimension, spacing, periodic axes, domain (None: from the
    particles), fluid boxes [(lo, hi)] and walls (walls.WallBox / WallPoints)."""

    name: str
    dim: int
    dx: float
    periodic: list
    domain: tuple | None
    fluid_boxes: list
    walls: list


def box_text(lo, hi, dim):
    return f"[{', '.join(f'{v:.6g}' for v in lo[:dim])}] to [{', '.join(f'{v:.6g}' for v in hi[:dim])}] m"


def _overlap(alo, ahi, blo, bhi, dx, dim):
    """Whether boxes a and b share a volume (more than touching faces), along the scene's axes."""
    tol = 1e-6 * dx
    return bool(np.all(np.minimum(ahi[:dim], bhi[:dim]) - np.maximum(alo[:dim], blo[:dim]) > tol))


def check_boxes(s: Layout, n_layers):
    """Geometry that can only blow up: overlapping fluid boxes, fluid inside wall layers (e.g. a tank shorter
    than the column), a box longer than the periodic length it wraps into (its particles would coincide).
    Fluid boxes outside every wall box are allowed (a free jet) but warned about where the scene has walls.
    Called by Scene.build (the warnings name the line that called build)."""
    fluid, dim, dx = s.fluid_boxes, s.dim, s.dx
    for i, (alo, ahi) in enumerate(fluid):
        for blo, bhi in fluid[i + 1:]:
            if _overlap(alo, ahi, blo, bhi, dx, dim):
                raise ConfigError(f"scene {s.name!r}: fluid boxes {box_text(alo, ahi, dim)} and "
                                  f"{box_text(blo, bhi, dim)} overlap: their particles would coincide")
    shells = wall_shells(s.walls, n_layers, dx, dim, s.periodic)
    for flo, fhi in fluid:
        for wlo, whi, face, slo, shi in shells:
            if _overlap(flo, fhi, slo, shi, dx, dim):
                raise ConfigError(
                    f"scene {s.name!r}: fluid box {box_text(flo, fhi, dim)} overlaps the wall layers of wall "
                    f"box {box_text(wlo, whi, dim)} at its {face} face ({box_text(slo, shi, dim)}): the fluid "
                    "must lie inside the walls (a tank shorter than the fluid column?)")
    walls = [(w.lo, w.hi) for w in boxes(s.walls)]
    if walls:
        for flo, fhi in fluid:
            if not any(_overlap(flo, fhi, wlo, whi, dx, dim) for wlo, whi in walls):
                warnings.warn(f"scene {s.name!r}: fluid box {box_text(flo, fhi, dim)} lies outside every "
                              "wall box (intended for a free jet; otherwise it falls out of the domain)",
                              stacklevel=3)
    _check_fill(s)
    _check_periodic_lengths(s, walls)


def _check_fill(s: Layout):
    """A warning for every fluid box the dx lattice fills to less than FILL_WARN of its volume (a box a
    fractional number of dx long: the lattice stops at the last whole cell), naming the volume built."""
    for lo, hi in s.fluid_boxes:
        cells = (hi[: s.dim] - lo[: s.dim]) / s.dx
        frac = float(np.prod(np.floor(cells + 1e-6) / cells))
        if frac < FILL_WARN:
            warnings.warn(f"scene {s.name!r}: fluid box {box_text(lo, hi, s.dim)} is "
                          f"{' x '.join(f'{c:.3g}' for c in cells)} dx at dx = {s.dx:.6g} m; the lattice fills "
                          f"{frac:.3f} of its volume (a resolution that makes its sides whole multiples of dx "
                          "builds it all)", stacklevel=3)


def _check_periodic_lengths(s: Layout, walls):
    if not any(s.periodic):
        return
    fluid = s.fluid_boxes
    if s.domain is not None:
        plo, phi = s.domain
    elif fluid:
        plo, phi = np.min([b[0] for b in fluid], axis=0), np.max([b[1] for b in fluid], axis=0)
    else:
        return
    for a in range(s.dim):
        if not s.periodic[a]:
            continue
        period = phi[a] - plo[a]
        for what, items in (("wall box", walls), ("fluid box", fluid)):
            for lo, hi in items:
                if hi[a] - lo[a] > period + 1e-6 * s.dx:
                    raise ConfigError(
                        f"scene {s.name!r}: {what} {box_text(lo, hi, s.dim)} is {hi[a] - lo[a]:.6g} m long "
                        f"along the periodic {'xyz'[a]} axis, whose period is {period:.6g} m: wrapped into it, "
                        "its particles would overlap each other (coincident particles); make it at most one "
                        "period long")


def check_period(name, periodic, period, dim, dx, R):
    """Each periodic length at least two support radii."""
    for a in range(dim):
        if periodic[a] and period[a] < 2.0 * R:
            raise ConfigError(
                f"scene {name!r}: periodic length along {'xyz'[a]} ({period[a]:.4g} m) must be at least "
                f"two support radii (2R = {2*R:.4g} m): {math.ceil(2 * R / dx - 1e-9)} particle spacings "
                f"or more across it (a finer resolution), {period[a] / dx:.4g} now"
            )


def check_coincident(name, explicit, allx, dlo, period, dim, dx):
    """A ConfigError naming a particle placed by add_fluid_particles / add_wall_particles (`explicit`: [(points,
    what)]) that coincides (within 1e-3 dx) with another particle of the scene: two on one site never separate."""
    if not explicit:
        return
    q = 1e-3 * dx

    def keys(x):
        x = np.array(x[:, :dim], np.float64)
        for a in range(dim):
            if period[a] > 0:
                x[:, a] = dlo[a] + np.mod(x[:, a] - dlo[a], period[a])
        return np.round(x / q).astype(np.int64)

    uniq, counts = np.unique(keys(allx), axis=0, return_counts=True)
    shared = {tuple(u) for u in uniq[counts > 1]}
    if not shared:
        return
    for pts, what in explicit:
        hit = [i for i, row in enumerate(keys(pts)) if tuple(row) in shared]
        if hit:
            i = hit[0]
            raise ConfigError(f"scene {name!r}: {what} particle {i} at {np.round(pts[i, :dim], 6).tolist()} "
                              f"coincides with another particle ({len(hit)} such of {len(pts)}): two particles on "
                              "one site never separate; move or drop them")


def check_inside(name, allx, dlo, dhi, dim):
    inside = np.all((allx[:, :dim] >= dlo[:dim] - 1e-9) & (allx[:, :dim] <= dhi[:dim] + 1e-9), axis=1)
    if not np.all(inside):
        k = int(np.argmin(inside))
        raise ConfigError(f"scene {name!r}: particle at {allx[k, :dim]} lies outside the domain "
                          f"[{dlo[:dim]}, {dhi[:dim]}] (the scene's lengths put fluid or walls outside its domain)")


# ---------------------------------------------------------------------------------------------- memory
def available_memory() -> int:
    """Available host memory [bytes] (Linux MemAvailable, else the free pages; 64 GiB where neither is known)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return 64 << 30


def max_particles_for_memory() -> int:
    return int(available_memory() // HOST_BYTES_PER_PARTICLE)


def _bytes(n) -> str:
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 1024:.3g} KiB"


def check_count(name, n, what, dx, max_particles):
    """Refuse, before allocating, a particle count beyond what this machine's memory holds (max_particles,
    default: the available host memory over HOST_BYTES_PER_PARTICLE), with the memory it would need."""
    limit = max_particles if max_particles is not None else max_particles_for_memory()
    if n > limit:
        raise ConfigError(
            f"scene {name!r}: {what} needs {n:.4g} particles at dx={dx:.4g} m: about "
            f"{_bytes(n * HOST_BYTES_PER_PARTICLE)} of host memory to build and {_bytes(n * DEVICE_BYTES_PER_PARTICLE)}"
            f" on the device, beyond the limit of {limit:.4g} particles "
            + ("(Scene.max_particles)" if max_particles is not None else
               f"(the {_bytes(available_memory())} of available host memory; set Scene.max_particles to change it)")
            + "; use a coarser dx (a lower resolution) or a smaller box")


# ---------------------------------------------------------------------------------------------- the start
def check_initial_density(ratio, p, phase, consts, model):
    """The initial pressure (e.g. hydrostatic) must give densities inside Model.rho_ratio_bounds, the blow-up
    detector's bounds, or the run 'blows up' at step 0: a ConfigError naming c0 and the smallest c0 that starts.
    From the inverse Tait EOS rho/rho0 = (1 + gamma p / (rho0 c0^2))^(1/gamma):
    c0^2 >= gamma p_max / (rho0 (hi^gamma - 1)) and c0^2 >= gamma |p_min| / (rho0 (1 - lo^gamma))."""
    lo, hi = model.rho_ratio_bounds
    bad = (ratio <= lo) | (ratio >= hi)
    if not np.any(bad):
        return
    k = int(phase[np.argmax(bad)])
    rho0, c0, gamma, _ = consts[k]
    pk = p[phase == k]
    need = 0.0
    if pk.max() > 0:
        need = max(need, gamma * pk.max() / (rho0 * (hi**gamma - 1.0)))
    if pk.min() < 0:
        need = max(need, gamma * -pk.min() / (rho0 * (1.0 - lo**gamma)))
    name = "Model.c0" if k == 0 else f"the c0 of phase {k} (Phase.c0)"
    r = ratio[phase == k]
    raise ConfigError(
        f"{name}={c0:.4g} m/s is too small for the initial pressure (from {pk.min():.4g} to {pk.max():.4g} Pa): the "
        f"initial density ratio would reach {r.min():.4g} to {r.max():.4g}, outside Model.rho_ratio_bounds "
        f"({lo:g}, {hi:g}); c0 must be at least {math.sqrt(need) * 1.001:.4g} m/s to start (weak compressibility "
        "usually takes 10 times the fastest speed)")
