"""Open boundaries on the host: the user-facing description (Scene.add_inlet / add_outlet), the buffer particles a
scene starts with, and the device struct the kernels read (kernels/open_boundary.py).  See docs/open-boundaries.md."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
import warp as wp

from .errors import ConfigError
from .lattice import lattice_box

BIG = 1.0e30
_AXES = {"x": 0, "y": 1, "z": 2}


def parse_direction(direction, dim, name):
    """'+x', '-z', ... -> (axis, sign)."""
    if not isinstance(direction, str) or len(direction) != 2 or direction[0] not in "+-" or direction[1] not in "xyz":
        raise ConfigError(f"{name} direction must be one of '+x', '-x', '+y', '-y'{', +z, -z' if dim == 3 else ''}, "
                          f"got {direction!r}")
    axis = _AXES[direction[1]]
    if axis >= dim:
        raise ConfigError(f"{name} direction {direction!r}: no {direction[1]} axis in {dim}D")
    return axis, (1 if direction[0] == "+" else -1)


@dataclass
class OpenBoundary:
    """One axis-aligned open boundary.  `plane` is the coordinate of the boundary plane along `axis`; `lo`/`hi` bound
    the section laterally (the `axis` components are ignored); `sign` gives the flow direction along `axis`.
    Inlet: buffer upstream of the plane, particles moving at `speed` (or the profile `speed_fn(X)`) along the flow
    direction with pressure `pressure`.  Outlet: buffer downstream, pressure `pressure` plus, with `level` set,
    the hydrostatic rho0 g (level - z) below the level (docs/open-boundaries.md#outlet)."""

    kind: str  # "inlet" or "outlet"
    axis: int
    sign: int
    plane: float
    lo: list
    hi: list
    layers: int
    pressure: float = 0.0
    speed: float = 0.0
    level: float | None = None  # outlet: height of the hydrostatic level along the up direction (-gravity)
    phase: int = 0  # inlet core phase
    frame_phase: int | None = None  # inlet sites outside core_lo/core_hi (default: phase)
    air_phase: int = 1
    air_fraction: float = 0.0  # inlet: share of core sites that are air (seeded, reproducible)
    core_lo: list | None = None
    core_hi: list | None = None
    seed: int = 0
    speed_fn: Callable | None = field(default=None, repr=False, compare=False)

    def length(self, dx):
        return self.layers * dx

    def normal(self):
        n = np.zeros(3)
        n[self.axis] = float(self.sign)
        return n

    def to_dict(self):
        d = asdict(self)
        d.pop("speed_fn")
        return d

    @classmethod
    def from_dict(cls, d):
        return cls(**{k: v for k, v in d.items() if k in cls.__dataclass_fields__ and k != "speed_fn"})

    def section_bounds(self):
        lo = np.array(self.lo, np.float64)
        hi = np.array(self.hi, np.float64)
        lo[self.axis], hi[self.axis] = -BIG, BIG
        return lo, hi


def inlet_buffer_particles(ob: OpenBoundary, dx, dim):
    """Lattice sites of an inlet buffer: `layers` layers upstream of the plane over the section (cell-centred)."""
    lo = np.array(ob.lo, np.float64)
    hi = np.array(ob.hi, np.float64)
    L = ob.length(dx)
    if ob.sign > 0:
        lo[ob.axis], hi[ob.axis] = ob.plane - L, ob.plane
    else:
        lo[ob.axis], hi[ob.axis] = ob.plane, ob.plane + L
    if dim == 2:
        lo[2] = hi[2] = 0.0
    pts = lattice_box(lo, hi, dx, dim)
    if len(pts) == 0:
        raise ConfigError(f"inlet section lo={ob.lo} hi={ob.hi} holds no lattice site for dx={dx}")
    return pts


def inlet_site_phases(ob: OpenBoundary, pts, rng):
    """Phases of inlet sites (host version of kernels/open_boundary.py inlet_site_phase)."""
    ph = np.full(len(pts), ob.phase, np.int32)
    if ob.core_lo is not None:
        clo, chi = np.array(ob.core_lo), np.array(ob.core_hi)
        clo[ob.axis], chi[ob.axis] = -BIG, BIG
        inside = np.all((pts >= clo) & (pts <= chi), axis=1)
        ph[~inside] = ob.frame_phase if ob.frame_phase is not None else ob.phase
    else:
        inside = np.ones(len(pts), bool)
    if ob.air_fraction > 0:
        air = rng.random(len(pts)) < ob.air_fraction
        ph[inside & air] = ob.air_phase
    return ph


def inlet_speeds(ob: OpenBoundary, pts):
    if ob.speed_fn is None:
        return np.full(len(pts), float(ob.speed))
    try:
        s = np.asarray(ob.speed_fn(pts), np.float64).reshape(-1)
    except Exception as e:  # a user's function failed: say which
        raise ConfigError(f"the inlet speed profile raised {type(e).__name__}: {e}") from e
    if s.shape != (len(pts),) or not np.all(np.isfinite(s)):
        raise ConfigError(f"the inlet speed profile must return {len(pts)} finite speeds")
    return s


def tait_density(p, rho0, c0, gamma, what="pressure"):
    """Density from pressure by the inverse Tait EOS (docs/model.md#eos), elementwise; a ConfigError names `what` if no
    density satisfies it."""
    arg = 1.0 + gamma * np.asarray(p, np.float64) / (rho0 * c0 * c0)
    if np.any(arg <= 0):
        raise ConfigError(f"{what} is below -rho0 c0^2 / gamma: no density satisfies the EOS")
    return rho0 * arg ** (1.0 / gamma)


def device_struct(obs, model, dx, dim, gravity, device):
    """The kernels' OpenBoundaries struct (arrays of length max(1, len(obs)))."""
    from warp_sph.kernels.enums import BoundaryKind
    from warp_sph.kernels.open_boundary import OpenBoundaries

    consts = np.array(model.phase_constants(), np.float64)  # (rho0, c0, gamma, mu) per phase
    up = -np.asarray(gravity, np.float64)
    gnorm = float(np.linalg.norm(up))
    up = up / gnorm if gnorm > 0 else np.array([0.0, 0.0, 1.0] if dim == 3 else [0.0, 1.0, 0.0])
    f = {k: [] for k in ("kind", "origin", "normal", "lo", "hi", "length", "p_ref", "hydro", "level", "core_lo",
                         "core_hi", "core_phase", "frame_phase", "air_phase", "air_fraction", "seed", "mass", "rhop")}
    for ob in obs:
        origin = np.zeros(3)
        origin[ob.axis] = ob.plane
        lo, hi = ob.section_bounds()
        if dim == 2:
            lo[2], hi[2] = -BIG, BIG
        f["kind"].append(int(BoundaryKind.INLET if ob.kind == "inlet" else BoundaryKind.OUTLET))
        f["origin"].append(origin)
        f["normal"].append(ob.normal())
        f["lo"].append(lo)
        f["hi"].append(hi)
        f["length"].append(ob.length(dx))
        f["p_ref"].append(float(ob.pressure))
        f["hydro"].append(int(ob.level is not None))
        f["level"].append(up * (ob.level if ob.level is not None else 0.0))
        if ob.core_lo is not None:
            clo, chi = np.array(ob.core_lo, np.float64), np.array(ob.core_hi, np.float64)
        else:
            clo, chi = lo.copy(), hi.copy()
        clo[ob.axis], chi[ob.axis] = -BIG, BIG
        if dim == 2:
            clo[2], chi[2] = -BIG, BIG
        f["core_lo"].append(clo)
        f["core_hi"].append(chi)
        f["core_phase"].append(int(ob.phase))
        f["frame_phase"].append(int(ob.frame_phase if ob.frame_phase is not None else ob.phase))
        f["air_phase"].append(int(ob.air_phase))
        f["air_fraction"].append(float(ob.air_fraction))
        f["seed"].append(int(ob.seed))
        m4, r4 = np.zeros(4), np.zeros(4)
        for c in range(len(consts)):
            rho = float(tait_density(ob.pressure, *consts[c, :3]))
            m4[c], r4[c] = rho * dx**dim, rho - consts[c, 0]
        f["mass"].append(m4)
        f["rhop"].append(r4)
    if not obs:  # a placeholder entry (count = 0: never read)
        for k, v in (("kind", 0), ("length", 0.0), ("p_ref", 0.0), ("hydro", 0), ("core_phase", 0),
                     ("frame_phase", 0), ("air_phase", 0), ("air_fraction", 0.0), ("seed", 0)):
            f[k].append(v)
        for k in ("origin", "normal", "lo", "hi", "level", "core_lo", "core_hi"):
            f[k].append(np.zeros(3))
        f["mass"].append(np.zeros(4))
        f["rhop"].append(np.zeros(4))
    a = lambda v, dt: wp.array(np.asarray(v), dtype=dt, device=device)  # noqa: E731
    s = OpenBoundaries()
    s.count = len(obs)
    s.kind = a(f["kind"], wp.int32)
    s.origin = a(f["origin"], wp.vec3)
    s.normal = a(f["normal"], wp.vec3)
    s.lo = a(f["lo"], wp.vec3)
    s.hi = a(f["hi"], wp.vec3)
    s.length = a(f["length"], float)
    s.p_ref = a(f["p_ref"], float)
    s.hydrostatic = a(f["hydro"], wp.int32)
    s.level = a(f["level"], wp.vec3)
    s.core_lo = a(f["core_lo"], wp.vec3)
    s.core_hi = a(f["core_hi"], wp.vec3)
    s.core_phase = a(f["core_phase"], wp.int32)
    s.frame_phase = a(f["frame_phase"], wp.int32)
    s.air_phase = a(f["air_phase"], wp.int32)
    s.air_fraction = a(f["air_fraction"], float)
    s.seed = a(f["seed"], wp.int32)
    s.mass_ph = a(f["mass"], wp.vec4)
    s.rhop_ph = a(f["rhop"], wp.vec4)
    return s
