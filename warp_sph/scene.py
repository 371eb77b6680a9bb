"""Scene: a plain description of what to simulate (particles on the dx lattice, walls, periodic axes, domain).

A scene is built with the same public API a user calls::

    scene = ws.Scene(dim=2, dx=0.01, gravity=(0, -9.81, 0), model=ws.Model(c0=20.0))
    scene.add_fluid_box((0, 0), (1, 0.5), pressure="hydrostatic")
    scene.add_wall_box((0, 0), (2, 1), slip="free")        # an open-top tank
    scene.build()                                           # -> ParticleSet (numpy arrays)
"""
from __future__ import annotations

import math
import numbers
import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from warp_sph.kernels.enums import Kind

from .errors import ConfigError
from .lattice import lattice_box
from .model import Model
from .open_boundary import (
    OpenBoundary,
    inlet_buffer_particles,
    inlet_site_phases,
    inlet_speeds,
    parse_direction,
    tait_density,
)

_FACES = ("-x", "+x", "-y", "+y", "-z", "+z")


FILL_WARN = 0.95  # a fluid box filled below this fraction of its volume by the lattice is a warning


@dataclass

class ParticleSet:
    """Host-side particle arrays of a built scene (float32/int32, positions always 3-component)."""

    x: np.ndarray
    v: np.ndarray
    rhop: np.ndarray  # rho - rho0
    mass: np.ndarray
    kind: np.ndarray
    phase: np.ndarray
    dim: int
    dx: float
    h: float
    domain_lo: np.ndarray
    domain_hi: np.ndarray
    period: np.ndarray  # box length along periodic axes, 0 elsewhere
    model: Model
    gravity: np.ndarray
    name: str = "custom"
    # wall particles: offset to the mirror image of the particle through the wall surface (r_I = r_w + mirror),
    # used for the no-slip velocity (docs/model.md#no-slip); 0 where unknown (then Adami's Shepard velocity is used)
    wall_mirror: np.ndarray = None
    # open boundaries (docs/open-boundaries.md): their descriptions, and per particle the boundary of a buffer particle
    open_boundaries: list = field(default_factory=list)
    obid: np.ndarray = None
    capacity: int | None = None  # particle slots on the device (open boundaries change the count)
    id: np.ndarray = None  # particle ids (None: 0..n-1); a restart keeps those of the run

    @property
    def n(self):
        return len(self.kind)

    @property
    def n_fluid(self):
        return int(np.count_nonzero(self.kind == Kind.FLUID))

    @property
    def n_wall(self):
        return int(np.count_nonzero((self.kind == Kind.WALL_FREE_SLIP) | (self.kind == Kind.WALL_NO_SLIP)))


def _vec(v, dim, name):
    try:
        a = np.asarray(v, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a sequence of {dim} numbers, got {v!r}") from None
    if a.size == dim:
        a = np.concatenate([a, np.zeros(3 - dim)])
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be a sequence of {dim} finite numbers, got {v!r}")
    if dim == 2 and a[2] != 0.0:
        raise ConfigError(f"{name}: the z component must be 0 in 2D, got {v!r}")
    return a


HOST_BYTES_PER_PARTICLE = 400  # building a scene: lattice, fields, ParticleSet arrays (float64 on the way)
DEVICE_BYTES_PER_PARTICLE = 400  # the solver's state and scratch arrays, the hash grid (a bound; 2D needs less)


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


def lattice_count(lo, hi, dx, dim) -> int:
    """How many points lattice_box(lo, hi, dx, dim) holds (computed without building them)."""
    return int(np.prod([math.floor((hi[a] - lo[a]) / dx + 1e-6) for a in range(dim)], dtype=float))


def _check_initial_density(ratio, p, phase, consts, model):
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


class Scene:
    """Builder of a particle configuration. All lengths in metres, velocities in m/s, pressures in Pa."""

    def __init__(self, dim: int, dx: float, gravity=(0.0, 0.0, 0.0), model: Model | None = None, name="custom",
                 max_particles: int | None = None):
        if isinstance(dim, (bool, np.bool_)) or not isinstance(dim, numbers.Integral) or dim not in (2, 3):
            raise ConfigError(f"Scene.dim must be the integer 2 or 3, got {dim!r}")
        if isinstance(dx, (bool, np.bool_)) or not isinstance(dx, numbers.Real) or not math.isfinite(dx) or dx <= 0:
            raise ConfigError(f"Scene.dx (particle spacing) must be a positive number, got {dx!r}")
        if max_particles is not None and (isinstance(max_particles, bool) or not isinstance(max_particles, numbers.Integral)
                                          or max_particles < 1):
            raise ConfigError(f"Scene.max_particles must be a positive integer or None, got {max_particles!r}")
        self.dim = int(dim)
        self.dx = float(dx)
        if isinstance(gravity, (str, bytes)):
            raise ConfigError(f"Scene.gravity must be a 3-vector of finite numbers [m/s^2], got {gravity!r}")
        try:
            g = np.asarray(gravity, dtype=np.float64).ravel()
        except (TypeError, ValueError):
            raise ConfigError(f"Scene.gravity must be a 3-vector of finite numbers [m/s^2], got {gravity!r}") from None
        if g.size == 2:
            g = np.concatenate([g, [0.0]])
        if g.size != 3 or not np.all(np.isfinite(g)):
            raise ConfigError(f"Scene.gravity must be a 3-vector of finite numbers, got {gravity!r}")
        if dim == 2 and g[2] != 0:
            raise ConfigError("Scene.gravity: z component must be 0 in 2D")
        self.gravity = g
        self.model = model if model is not None else Model()
        if not isinstance(self.model, Model):
            raise ConfigError(f"Scene.model must be a warp_sph.Model, got {type(model).__name__}")
        self.name = name
        self._fluid = []  # (points, velocity, pressure, phase)
        self._fluid_boxes = []
        self._explicit = []  # (points, what): particles placed one by one, checked for coincidence at build()
        # ("box", lo, hi, layers, kind, faces, velocity) or ("points", pts, kind, velocity, mirror)
        self._wall_specs = []
        self.periodic = [False, False, False]
        self.domain = None
        self.metrics: Callable | None = None  # f(snapshot dict) -> dict of scene metrics
        # True where metrics(snap) reads no particle by position in the arrays (sums, means, extremes, fits, ids):
        # Simulation.run then hands it the solver-order snapshot when nothing else needs the id order
        self.metrics_any_order: bool = False
        self.info: dict = {}  # scene parameters/reference values recorded in summary.json
        # what warp_sph.scenes.load built it from (scene, resolution, parameters, model overrides); None for a scene
        # built by hand.  Recorded in the snapshots: a restart or resume refuses a changed parameter
        self.load_arguments: dict | None = None
        self._open = []  # OpenBoundary
        self.capacity: int | None = None  # device particle slots (None: 1.5 n + 1024 with open boundaries)
        # the most particles the scene may build (None: what the available host memory holds, see _check_count)
        self.max_particles: int | None = max_particles

    # ------------------------------------------------------------------ fluid
    def add_fluid_box(self, lo, hi, velocity=None, pressure=None, phase=0):
        """Fill [lo, hi] with fluid particles on the dx lattice.

        velocity: None (rest), a vector, or f(X) -> V for X of shape (N, 3).
        pressure: None (0), a number, "hydrostatic" (rho0 g depth below the box top), or f(X) -> p.
        phase: phase id (0 = the Model's fluid, 1.. = Model.phases).
        """
        phase = self._phase(phase)
        lo = _vec(lo, self.dim, "add_fluid_box lo")
        hi = _vec(hi, self.dim, "add_fluid_box hi")
        if np.any(hi[: self.dim] - lo[: self.dim] < self.dx):
            raise ConfigError(f"add_fluid_box: empty box lo={lo[:self.dim]} hi={hi[:self.dim]} for dx={self.dx}: no particle "
                              "fits (resolution too coarse for this box, or the scene's lengths leave it no room)")
        self._check_count(lattice_count(lo, hi, self.dx, self.dim), f"add_fluid_box {self._box_text(lo, hi)}")
        pts = lattice_box(lo, hi, self.dx, self.dim)
        if isinstance(pressure, str) and pressure == "hydrostatic":
            top = self._box_top(lo, hi)
            g = self.gravity
            rho = self.model.rho0 if phase == 0 else self.model.phases[phase - 1].rho0
            pressure = lambda X, top=top, g=g, rho=rho: rho * ((X - top) @ g)  # noqa: E731
        elif isinstance(pressure, str):
            raise ConfigError(f"add_fluid_box pressure must be None, a number, 'hydrostatic' or a function, got {pressure!r}")
        self._check_constant_velocity(velocity, "add_fluid_box velocity")
        self._fluid.append((pts, velocity, pressure, phase))
        self._fluid_boxes.append((lo, hi))
        return len(pts)

    def add_fluid_particles(self, x, velocity=None, pressure=None, phase=0):
        """Add fluid particles at explicit positions x (N, dim or 3); phase: an id, or an (N,) array of ids."""
        pts = self._points(x, "add_fluid_particles x")
        if np.ndim(phase) == 0:
            phase = self._phase(phase)
        else:
            ph = np.asarray(phase)
            if ph.shape != (len(pts),) or not np.issubdtype(ph.dtype, np.integer):
                raise ConfigError(f"add_fluid_particles phase must be an integer or {len(pts)} integers")
            for c in np.unique(ph):
                self._phase(int(c))
            phase = ph.astype(np.int32)
        if np.ndim(velocity) <= 1:  # a constant (per-particle (N, dim) arrays are checked at build)
            self._check_constant_velocity(velocity, "add_fluid_particles velocity")
        self._explicit.append((pts, "add_fluid_particles"))
        self._fluid.append((pts, velocity, pressure, phase))
        return len(pts)

    def _phase(self, phase):
        n = self.model.n_phases
        if isinstance(phase, bool) or not isinstance(phase, (int, np.integer)) or not 0 <= phase < n:
            raise ConfigError(f"phase must be an integer in [0, {n - 1}] (the Model has {n} phase(s)), got {phase!r}")
        return int(phase)

    def _box_top(self, lo, hi):
        g = self.gravity
        if not np.any(g):
            return hi.copy()
        # the corner furthest against gravity
        return np.where(g < 0, hi, np.where(g > 0, lo, 0.5 * (lo + hi)))

    def _points(self, x, name):
        a = np.asarray(x, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] not in (self.dim, 3) or len(a) == 0:
            raise ConfigError(f"{name} must be a non-empty array of shape (N, {self.dim})")
        if a.shape[1] == 2:
            a = np.concatenate([a, np.zeros((len(a), 1))], axis=1)
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"{name} contains non-finite values")
        return a

    # ------------------------------------------------------------------ walls
    def add_wall_box(self, lo, hi, thickness_layers=None, slip="free", faces="tank", velocity=None):
        """Dummy wall particles (Adami 2012) lining the box [lo, hi] from outside.

        faces: "tank" (every face but the top, i.e. the one against gravity), "all", or a list such as ["-y", "+y"].
        slip: "free" or "no-slip".  Faces along periodic axes are skipped.
        velocity: None (at rest), a vector or f(X) -> V: the prescribed velocity of these wall particles (a moving
        plate or lid; call once per face for walls that move differently).  Continuity takes the wall-normal part of
        it (a sliding wall neither compresses nor expands the fluid), the viscous term all of it.
        """
        lo = _vec(lo, self.dim, "add_wall_box lo")
        hi = _vec(hi, self.dim, "add_wall_box hi")
        if np.any(hi[: self.dim] <= lo[: self.dim]):
            raise ConfigError(f"add_wall_box: empty box lo={lo[:self.dim]} hi={hi[:self.dim]}")
        kind = self._slip_kind(slip)
        if thickness_layers is not None and (not isinstance(thickness_layers, int) or thickness_layers < 1):
            raise ConfigError(f"add_wall_box thickness_layers must be a positive integer, got {thickness_layers!r}")
        if faces == "all":
            fl = list(_FACES[: 2 * self.dim])
        elif faces == "tank":
            g = self.gravity
            fl = list(_FACES[: 2 * self.dim])
            if np.any(g):
                a = int(np.argmax(np.abs(g)))
                fl.remove(("+" if g[a] < 0 else "-") + "xyz"[a])
        else:
            fl = list(faces)
            bad = [f for f in fl if f not in _FACES[: 2 * self.dim]]
            if bad:
                raise ConfigError(f"add_wall_box faces: unknown face(s) {bad}; use {list(_FACES[:2*self.dim])}")
        self._check_constant_velocity(velocity, "add_wall_box velocity")
        self._wall_specs.append(("box", lo, hi, thickness_layers, kind, fl, velocity))

    def add_wall_particles(self, x, slip="free", velocity=None, mirror=None):
        """Dummy wall particles at explicit positions (N, dim or 3), optionally with a prescribed wall velocity and
        `mirror`: the offset (N, 3) from each particle to its mirror image through the wall surface (used for the
        no-slip velocity; without it Adami's extrapolated velocity is used)."""
        pts = self._points(x, "add_wall_particles x")
        self._explicit.append((pts, "add_wall_particles"))
        self._wall_specs.append(("points", pts, self._slip_kind(slip), velocity, mirror))

    @staticmethod
    def _slip_kind(slip):
        if slip in ("free", "free-slip", "free_slip"):
            return Kind.WALL_FREE_SLIP
        if slip in ("no-slip", "noslip", "no_slip"):
            return Kind.WALL_NO_SLIP
        raise ConfigError(f"slip must be 'free' or 'no-slip', got {slip!r}")

    # ------------------------------------------------------------------ open boundaries (docs/open-boundaries.md)
    def _section(self, lo, hi, direction, name):
        axis, sign = parse_direction(direction, self.dim, name)
        lo = _vec(lo, self.dim, f"{name} lo")
        hi = _vec(hi, self.dim, f"{name} hi")
        if abs(lo[axis] - hi[axis]) > 1e-9 * max(1.0, abs(lo[axis])):
            raise ConfigError(f"{name}: lo and hi must share the {'xyz'[axis]} coordinate (the plane), got "
                              f"{lo[axis]} and {hi[axis]}")
        for a in range(self.dim):
            if a != axis and hi[a] - lo[a] < self.dx:
                raise ConfigError(f"{name}: the section is narrower than dx along {'xyz'[a]}")
        return axis, sign, float(lo[axis]), lo, hi

    def _layers(self, layers, name):
        n_min = int(math.ceil(2.0 * self.smoothing_length() / self.dx - 1e-9)) + 1  # ceil(R/dx) + 1
        if layers is None:
            return n_min + 1
        if isinstance(layers, bool) or not isinstance(layers, int) or layers < n_min:
            raise ConfigError(f"{name} layers must be an integer >= ceil(R/dx) + 1 = {n_min}, got {layers!r}")
        return layers

    def add_inlet(self, lo, hi, direction, speed, pressure=0.0, layers=None, phase=0, frame_phase=None,
                  air_phase=1, air_fraction=0.0, core_lo=None, core_hi=None, seed=0):
        """Inflow through the section [lo, hi] of an axis-aligned plane (lo and hi share the plane coordinate) in the
        flow `direction` ('+x', '-z', ...): a buffer of inlet particles upstream of the plane moves at `speed` (m/s, or
        f(X) -> (N,) speeds: a profile over the section) with pressure `pressure`; a particle crossing the plane turns
        into fluid and a new one enters the buffer (docs/open-boundaries.md#inlet).  Two-phase inflow: sites inside
        [core_lo, core_hi] are `phase`, with `air_fraction` of them randomly `air_phase` (seeded); sites outside are
        `frame_phase`."""
        axis, sign, plane, lo, hi = self._section(lo, hi, direction, "add_inlet")
        fn = speed if callable(speed) else None
        if fn is None and (isinstance(speed, bool) or not isinstance(speed, (int, float)) or not speed > 0
                           or not math.isfinite(speed)):
            raise ConfigError(f"add_inlet speed must be a positive number (m/s) or a function, got {speed!r}")
        if not isinstance(pressure, (int, float)) or not math.isfinite(pressure):
            raise ConfigError(f"add_inlet pressure must be a number (Pa), got {pressure!r}")
        if not isinstance(air_fraction, (int, float)) or not 0.0 <= air_fraction < 1.0:
            raise ConfigError(f"add_inlet air_fraction must be in [0, 1), got {air_fraction!r}")
        for ph in (phase, air_phase if air_fraction > 0 else phase, frame_phase if frame_phase is not None else phase):
            self._phase(ph)
        if (core_lo is None) != (core_hi is None):
            raise ConfigError("add_inlet: give both core_lo and core_hi, or neither")
        clo = chi = None
        if core_lo is not None:
            clo = _vec(core_lo, self.dim, "add_inlet core_lo").tolist()
            chi = _vec(core_hi, self.dim, "add_inlet core_hi").tolist()
        ob = OpenBoundary("inlet", axis, sign, plane, lo.tolist(), hi.tolist(), self._layers(layers, "add_inlet"),
                          pressure=float(pressure), speed=float(speed) if fn is None else 0.0, phase=int(phase),
                          frame_phase=frame_phase, air_phase=int(air_phase), air_fraction=float(air_fraction),
                          core_lo=clo, core_hi=chi, seed=int(seed), speed_fn=fn)
        self._open.append(ob)
        return ob

    def add_outlet(self, lo, hi, direction, pressure=0.0, level=None, layers=None):
        """Outflow through the section [lo, hi] of an axis-aligned plane, `direction` pointing out of the domain: fluid
        crossing the plane becomes outlet particles (velocity extrapolated from the fluid, prescribed pressure:
        `pressure` plus, if `level` is given, rho0 g (level - height) below it), deleted past the buffer
        (docs/open-boundaries.md#outlet).  Fluid the scene places inside the buffer starts as outlet particles."""
        axis, sign, plane, lo, hi = self._section(lo, hi, direction, "add_outlet")
        if not isinstance(pressure, (int, float)) or not math.isfinite(pressure):
            raise ConfigError(f"add_outlet pressure must be a number (Pa), got {pressure!r}")
        if level is not None and (not isinstance(level, (int, float)) or not math.isfinite(level)):
            raise ConfigError(f"add_outlet level must be a number (m) or None, got {level!r}")
        if level is not None and not np.any(self.gravity):
            raise ConfigError("add_outlet level (hydrostatic outlet pressure) needs gravity")
        ob = OpenBoundary("outlet", axis, sign, plane, lo.tolist(), hi.tolist(), self._layers(layers, "add_outlet"),
                          pressure=float(pressure), level=None if level is None else float(level))
        self._open.append(ob)
        return ob

    def _open_particles(self, model):
        """Inlet buffer particles: (x, v, rhop, mass, phase, obid)."""
        out = []
        rng = np.random.default_rng(0)
        consts = np.array(model.phase_constants(), np.float64)
        for b, ob in enumerate(self._open):
            if ob.kind != "inlet":
                continue
            rng = np.random.default_rng(ob.seed)
            pts = inlet_buffer_particles(ob, self.dx, self.dim)
            ph = inlet_site_phases(ob, pts, rng)
            v = np.zeros((len(pts), 3))
            v[:, ob.axis] = ob.sign * inlet_speeds(ob, pts)
            rho = np.array([tait_density(ob.pressure, *consts[c, :3], what="inlet pressure")
                            for c in range(len(consts))])[ph]
            out.append((pts, v, rho - consts[ph, 0], rho * self.dx**self.dim, ph, np.full(len(pts), b, np.int32)))
        return out

    # ------------------------------------------------------------------ domain
    def set_periodic(self, x=False, y=False, z=False):
        """Periodic axes. The periodic box is the domain (set_domain) or, if unset, the union of the fluid boxes."""
        if z and self.dim == 2:
            raise ConfigError("set_periodic: z cannot be periodic in 2D")
        self.periodic = [bool(x), bool(y), bool(z)]

    def set_domain(self, lo, hi):
        """Domain box: particles leaving it stop the run; along periodic axes it is the periodic box."""
        lo = _vec(lo, self.dim, "set_domain lo")
        hi = _vec(hi, self.dim, "set_domain hi")
        if np.any(hi[: self.dim] <= lo[: self.dim]):
            raise ConfigError(f"set_domain: empty domain lo={lo[:self.dim]} hi={hi[:self.dim]}")
        self.domain = (lo, hi)

    # ------------------------------------------------------------------ build
    def smoothing_length(self):
        return self.model.smoothing_length(self.dim, self.dx)

    def build(self) -> ParticleSet:
        if not self._fluid:
            raise ConfigError("the scene has no fluid particles (add_fluid_box or add_fluid_particles)")
        dim, dx = self.dim, self.dx
        h = self.smoothing_length()
        R = 2.0 * h
        model = self.model
        self._check_boxes(int(math.ceil(R / dx - 1e-9)))
        self._check_count(sum(len(f[0]) for f in self._fluid) + self._wall_lattice_count(R), "the scene")
        fluid_x = np.concatenate([f[0] for f in self._fluid])
        # speeds and pressures
        fv, fp = [], []
        fph = []
        for pts, vel, pres, ph in self._fluid:
            fv.append(self._eval_field(vel, pts, 3, "velocity"))
            fp.append(self._eval_field(pres, pts, 1, "pressure")[:, 0])
            fph.append(np.broadcast_to(np.asarray(ph, np.int32), (len(pts),)))
        fluid_v = np.concatenate(fv)
        fluid_p = np.concatenate(fp)
        fluid_ph = np.concatenate(fph).astype(np.int32)
        if dim == 2:
            fluid_v[:, 2] = 0.0
        # defaults for c0 and U_max (docs/model.md#sound-speed)
        zs = fluid_x @ (-self.gravity / max(np.linalg.norm(self.gravity), 1e-30)) if np.any(self.gravity) else None
        H = float(zs.max() - zs.min() + dx) if zs is not None else 0.0
        gmag = float(np.linalg.norm(self.gravity))
        umax0 = float(np.max(np.linalg.norm(fluid_v, axis=1))) if len(fluid_v) else 0.0
        for ob in self._open:
            if ob.kind == "inlet":
                umax0 = max(umax0, float(np.max(np.abs(inlet_speeds(ob, inlet_buffer_particles(ob, dx, dim))))))
        U_ref = max(umax0, math.sqrt(2.0 * gmag * H))
        changes = {}
        if model.c0 is None:
            p0 = fluid_p[fluid_ph == 0]  # c0 of phase 0 from its own pressures (further phases: x 4.3)
            pmax = float(np.max(np.abs(p0))) if p0.size else 0.0
            c0 = 10.0 * max(umax0, math.sqrt(gmag * H), math.sqrt(pmax / model.rho0))
            if c0 <= 0:
                raise ConfigError("Model.c0 is not set and cannot be estimated (no velocity, gravity or pressure)")
            changes["c0"] = c0
        if model.U_max is None:
            changes["U_max"] = U_ref if U_ref > 0 else 0.1 * (changes.get("c0") or model.c0)
        if changes:
            model = model.replace(**changes)
        # open boundaries: fluid past an outlet plane starts in its buffer (beyond the buffer it is dropped)
        fluid_kind = np.full(len(fluid_x), Kind.FLUID, np.int32)
        fluid_ob = np.full(len(fluid_x), -1, np.int32)
        keep = np.ones(len(fluid_x), bool)
        for b, ob in enumerate(self._open):
            if ob.kind != "outlet":
                continue
            slo, shi = ob.section_bounds()
            inside = np.all((fluid_x[:, :dim] >= slo[:dim]) & (fluid_x[:, :dim] <= shi[:dim]), axis=1)
            s = (fluid_x[:, ob.axis] - ob.plane) * ob.sign
            buf = inside & (s > 0) & (s <= ob.length(dx)) & (fluid_kind == Kind.FLUID)
            fluid_kind[buf] = Kind.OUTLET
            fluid_ob[buf] = b
            keep &= ~(inside & (s > ob.length(dx)))
        if not np.all(keep):
            fluid_x, fluid_v, fluid_p, fluid_ph = fluid_x[keep], fluid_v[keep], fluid_p[keep], fluid_ph[keep]
            fluid_kind, fluid_ob = fluid_kind[keep], fluid_ob[keep]
        inl = self._open_particles(model)
        # walls
        wall_x, wall_k, wall_v, wall_m = [], [], [], []
        for spec in self._wall_specs:
            if spec[0] == "box":
                _, lo, hi, layers, kind, faces, vel = spec
                n = layers if layers is not None else int(math.ceil(R / dx - 1e-9))
                pts = self._wall_layers(lo, hi, n, faces)
                wall_x.append(pts)
                wall_k.append(np.full(len(pts), kind, np.int32))
                wall_v.append(self._eval_field(vel, pts, 3, "add_wall_box velocity"))
                # point reflection through the nearest point of the box surface
                wall_m.append(2.0 * (np.clip(pts, lo, hi) - pts))
            else:
                _, pts, kind, vel, mirror = spec
                wall_x.append(pts)
                wall_k.append(np.full(len(pts), kind, np.int32))
                wall_v.append(self._eval_field(vel, pts, 3, "add_wall_particles velocity"))
                wall_m.append(self._eval_field(mirror, pts, 3, "add_wall_particles mirror"))
        wx = np.concatenate(wall_x) if wall_x else np.zeros((0, 3))
        wk = np.concatenate(wall_k) if wall_k else np.zeros(0, np.int32)
        wv = np.concatenate(wall_v) if wall_v else np.zeros((0, 3))
        wm = np.concatenate(wall_m) if wall_m else np.zeros((0, 3))
        # domain and periodic box
        ix = np.concatenate([o[0] for o in inl]) if inl else np.zeros((0, 3))
        allx = np.concatenate([fluid_x, wx, ix])
        if self.domain is not None:
            dlo, dhi = self.domain[0].copy(), self.domain[1].copy()
        else:
            plo, phi = allx.min(axis=0), allx.max(axis=0)
            ext = np.maximum(phi - plo, dx)
            dlo = plo - (0.5 * ext + 4 * R)
            dhi = phi + (0.5 * ext + 4 * R)
            if self._fluid_boxes:
                blo = np.min([b[0] for b in self._fluid_boxes], axis=0)
                bhi = np.max([b[1] for b in self._fluid_boxes], axis=0)
                for a in range(3):
                    if self.periodic[a]:
                        dlo[a], dhi[a] = blo[a], bhi[a]
        if dim == 2:
            dlo[2], dhi[2] = 0.0, 0.0
        period = np.zeros(3)
        for a in range(dim):
            if self.periodic[a]:
                period[a] = dhi[a] - dlo[a]
                if period[a] < 2.0 * R:
                    raise ConfigError(
                        f"scene {self.name!r}: periodic length along {'xyz'[a]} ({period[a]:.4g} m) must be at least "
                        f"two support radii (2R = {2*R:.4g} m): {math.ceil(2 * R / self.dx - 1e-9)} particle spacings "
                        f"or more across it (a finer resolution), {period[a] / self.dx:.4g} now"
                    )
        # wrap particles into the periodic box and check all are in the domain
        for a in range(dim):
            if period[a] > 0:
                allx[:, a] = dlo[a] + np.mod(allx[:, a] - dlo[a], period[a])
        self._check_coincident(allx, dlo, period)
        inside = np.all((allx[:, :dim] >= dlo[:dim] - 1e-9) & (allx[:, :dim] <= dhi[:dim] + 1e-9), axis=1)
        if not np.all(inside):
            k = int(np.argmin(inside))
            raise ConfigError(f"scene {self.name!r}: particle at {allx[k, :dim]} lies outside the domain "
                              f"[{dlo[:dim]}, {dhi[:dim]}] (the scene's lengths put fluid or walls outside its domain)")
        nf = len(fluid_x)
        # initial density from the initial pressure (docs/model.md#eos), mass = rho dx^n
        consts = np.array(model.phase_constants(), dtype=np.float64)  # (rho0, c0, gamma, mu) per phase
        rho0, c0, g = consts[fluid_ph, 0], consts[fluid_ph, 1], consts[fluid_ph, 2]
        rho_f = tait_density(fluid_p, rho0, c0, g, what="initial pressure")
        _check_initial_density(rho_f / rho0, fluid_p, fluid_ph, consts, model)
        rho0 = model.rho0  # walls: phase 0
        vol = dx**dim
        cat = lambda k, empty: np.concatenate([o[k] for o in inl]) if inl else empty  # noqa: E731
        ni = len(ix)
        rhop = np.concatenate([rho_f - consts[fluid_ph, 0], np.zeros(len(wx)), cat(2, np.zeros(0))])
        mass = np.concatenate([rho_f * vol, np.full(len(wx), rho0 * vol), cat(3, np.zeros(0))])
        kind = np.concatenate([fluid_kind, wk, np.full(ni, Kind.INLET, np.int32)])
        v = np.concatenate([fluid_v, wv, cat(1, np.zeros((0, 3)))])
        phase = np.concatenate([fluid_ph, np.zeros(len(wx), np.int32), cat(4, np.zeros(0, np.int32))])
        obid = np.concatenate([fluid_ob, np.full(len(wx), -1, np.int32), cat(5, np.zeros(0, np.int32))])
        capacity = self.capacity
        if capacity is not None and (isinstance(capacity, bool) or not isinstance(capacity, (int, np.integer))
                                     or capacity < len(kind)):
            raise ConfigError(f"capacity must be an integer >= the {len(kind)} particles of the scene, got {capacity!r}")
        return ParticleSet(
            x=allx.astype(np.float32),
            v=v.astype(np.float32),
            rhop=rhop.astype(np.float32),
            mass=mass.astype(np.float32),
            kind=kind.astype(np.int32),
            phase=phase.astype(np.int32),
            dim=dim,
            dx=dx,
            h=h,
            domain_lo=dlo,
            domain_hi=dhi,
            period=period,
            model=model,
            gravity=self.gravity.copy(),
            name=self.name,
            wall_mirror=np.concatenate([np.zeros((nf, 3)), wm, np.zeros((ni, 3))]).astype(np.float32),
            open_boundaries=list(self._open),
            obid=obid.astype(np.int32),
            capacity=capacity,
        )

    # ------------------------------------------------------------------ input checks
    def _box_text(self, lo, hi):
        d = self.dim
        return f"[{', '.join(f'{v:.6g}' for v in lo[:d])}] to [{', '.join(f'{v:.6g}' for v in hi[:d])}] m"

    def _overlap(self, alo, ahi, blo, bhi):
        """Whether boxes a and b share a volume (more than touching faces), along the scene's axes."""
        tol = 1e-6 * self.dx
        d = self.dim
        return bool(np.all(np.minimum(ahi[:d], bhi[:d]) - np.maximum(alo[:d], blo[:d]) > tol))

    def _wall_shells(self, n_default):
        """(wall box lo, hi, face, shell lo, shell hi) of each face of each wall box: the slab its wall layers fill."""
        out = []
        for spec in self._wall_specs:
            if spec[0] != "box":
                continue
            _, lo, hi, layers, _, faces, _ = spec
            n = (layers if layers is not None else n_default) * self.dx
            elo, ehi = lo.copy(), hi.copy()
            for a in range(self.dim):
                if not self.periodic[a]:
                    elo[a] -= n if f"-{'xyz'[a]}" in faces else 0.0
                    ehi[a] += n if f"+{'xyz'[a]}" in faces else 0.0
            for f in faces:
                a = "xyz".index(f[1])
                if self.periodic[a]:
                    continue
                slo, shi = elo.copy(), ehi.copy()
                if f[0] == "-":
                    shi[a] = lo[a]
                else:
                    slo[a] = hi[a]
                out.append((lo, hi, f, slo, shi))
        return out

    def _check_boxes(self, n_layers):
        """Geometry that can only blow up: overlapping fluid boxes, fluid inside wall layers (e.g. a tank shorter
        than the column), a box longer than the periodic length it wraps into (its particles would coincide).
        Fluid boxes outside every wall box are allowed (a free jet) but warned about where the scene has walls."""
        boxes = self._fluid_boxes
        for i, (alo, ahi) in enumerate(boxes):
            for blo, bhi in boxes[i + 1:]:
                if self._overlap(alo, ahi, blo, bhi):
                    raise ConfigError(f"scene {self.name!r}: fluid boxes {self._box_text(alo, ahi)} and "
                                      f"{self._box_text(blo, bhi)} overlap: their particles would coincide")
        shells = self._wall_shells(n_layers)
        for flo, fhi in boxes:
            for wlo, whi, face, slo, shi in shells:
                if self._overlap(flo, fhi, slo, shi):
                    raise ConfigError(
                        f"scene {self.name!r}: fluid box {self._box_text(flo, fhi)} overlaps the wall layers of wall "
                        f"box {self._box_text(wlo, whi)} at its {face} face ({self._box_text(slo, shi)}): the fluid "
                        "must lie inside the walls (a tank shorter than the fluid column?)")
        walls = [(spec[1], spec[2]) for spec in self._wall_specs if spec[0] == "box"]
        if walls:
            for flo, fhi in boxes:
                if not any(self._overlap(flo, fhi, wlo, whi) for wlo, whi in walls):
                    warnings.warn(f"scene {self.name!r}: fluid box {self._box_text(flo, fhi)} lies outside every "
                                  "wall box (intended for a free jet; otherwise it falls out of the domain)",
                                  stacklevel=3)
        self._check_fill(boxes)
        self._check_periodic_lengths(walls, boxes)

    def _check_fill(self, boxes):
        """A warning for every fluid box the dx lattice fills to less than FILL_WARN of its volume (a box a
        fractional number of dx long: the lattice stops at the last whole cell), naming the volume built."""
        for lo, hi in boxes:
            cells = (hi[: self.dim] - lo[: self.dim]) / self.dx
            frac = float(np.prod(np.floor(cells + 1e-6) / cells))
            if frac < FILL_WARN:
                warnings.warn(f"scene {self.name!r}: fluid box {self._box_text(lo, hi)} is "
                              f"{' x '.join(f'{c:.3g}' for c in cells)} dx at dx = {self.dx:.6g} m; the lattice fills "
                              f"{frac:.3f} of its volume (a resolution that makes its sides whole multiples of dx "
                              "builds it all)", stacklevel=3)

    def _check_periodic_lengths(self, walls, boxes):
        if not any(self.periodic):
            return
        if self.domain is not None:
            plo, phi = self.domain
        elif boxes:
            plo, phi = np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)
        else:
            return
        for a in range(self.dim):
            if not self.periodic[a]:
                continue
            period = phi[a] - plo[a]
            for what, items in (("wall box", walls), ("fluid box", boxes)):
                for lo, hi in items:
                    if hi[a] - lo[a] > period + 1e-6 * self.dx:
                        raise ConfigError(
                            f"scene {self.name!r}: {what} {self._box_text(lo, hi)} is {hi[a] - lo[a]:.6g} m long "
                            f"along the periodic {'xyz'[a]} axis, whose period is {period:.6g} m: wrapped into it, "
                            "its particles would overlap each other (coincident particles); make it at most one "
                            "period long")

    def _wall_lattice_count(self, R):
        """Lattice points the wall layers of the wall boxes are cut from (what build allocates for them)."""
        n = 0
        for lo, hi, *_ in [(s[1], s[2]) for s in self._wall_specs if s[0] == "box"]:
            ext = (hi - lo)[: self.dim] + 2 * (R + self.dx)
            n += int(np.prod(np.floor(ext / self.dx + 1e-6)))
        return n + sum(len(s[1]) for s in self._wall_specs if s[0] == "points")

    def _check_coincident(self, allx, dlo, period):
        """A ConfigError naming a particle placed by add_fluid_particles / add_wall_particles that coincides (within
        1e-3 dx) with another particle of the scene: two particles on one site never separate."""
        if not self._explicit:
            return
        dim, q = self.dim, 1e-3 * self.dx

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
        for pts, what in self._explicit:
            hit = [i for i, row in enumerate(keys(pts)) if tuple(row) in shared]
            if hit:
                i = hit[0]
                raise ConfigError(f"scene {self.name!r}: {what} particle {i} at {np.round(pts[i, :dim], 6).tolist()} "
                                  f"coincides with another particle ({len(hit)} such of {len(pts)}): two particles on "
                                  "one site never separate; move or drop them")

    def _check_count(self, n, what):
        """Refuse, before allocating, a particle count beyond what this machine's memory holds (max_particles,
        default: the available host memory over HOST_BYTES_PER_PARTICLE), with the memory it would need."""
        limit = self.max_particles if self.max_particles is not None else max_particles_for_memory()
        if n > limit:
            raise ConfigError(
                f"scene {self.name!r}: {what} needs {n:.4g} particles at dx={self.dx:.4g} m: about "
                f"{_bytes(n * HOST_BYTES_PER_PARTICLE)} of host memory to build and {_bytes(n * DEVICE_BYTES_PER_PARTICLE)}"
                f" on the device, beyond the limit of {limit:.4g} particles "
                + ("(Scene.max_particles)" if self.max_particles is not None else
                   f"(the {_bytes(available_memory())} of available host memory; set Scene.max_particles to change it)")
                + "; use a coarser dx (a lower resolution) or a smaller box")

    def _check_constant_velocity(self, v, name):
        """A constant velocity: dim finite numbers (a 3-vector in 2D must have a zero z component)."""
        if v is None or callable(v):
            return
        try:
            a = np.asarray(v, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ConfigError(f"{name} must be None, a vector of {self.dim} numbers or a function f(X), got {v!r}") from None
        if a.size not in (self.dim, 3) or (self.dim == 2 and a.size == 3 and a[2] != 0.0) or not np.all(np.isfinite(a)):
            raise ConfigError(f"{name} must be None, a vector of {self.dim} finite numbers or a function f(X), got {v!r}")

    def _eval_field(self, f, pts, ncomp, name):
        n = len(pts)
        if f is None:
            return np.zeros((n, ncomp))
        if callable(f):
            try:
                val = np.asarray(f(pts), dtype=np.float64)
            except Exception as e:  # a user's function failed: say which
                raise ConfigError(f"the {name} function raised {type(e).__name__}: {e}") from e
        else:
            val = np.asarray(f, dtype=np.float64)
        if ncomp == 1:
            val = np.broadcast_to(val.reshape(-1) if val.size == n else val, (n,)).reshape(n, 1)
        else:
            if val.ndim == 1 and val.size in (2, 3):
                val = np.concatenate([val, np.zeros(3 - val.size)])
                val = np.broadcast_to(val, (n, 3))
            elif val.ndim == 2 and val.shape == (n, 2):
                val = np.concatenate([val, np.zeros((n, 1))], axis=1)
            if val.shape != (n, 3):
                raise ConfigError(f"{name} must be a vector or a function returning shape (N, {self.dim})")
        if not np.all(np.isfinite(val)):
            raise ConfigError(f"{name} has non-finite values")
        return np.array(val, dtype=np.float64)

    def _wall_layers(self, lo, hi, n, faces):
        dim, dx = self.dim, self.dx
        elo, ehi = lo.copy(), hi.copy()
        for a in range(dim):
            if self.periodic[a]:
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
