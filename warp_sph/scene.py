"""Scene: a plain description of what to simulate (particles on the dx lattice, walls, periodic axes, domain).

A scene is built with the same public API a user calls::

    scene = ws.Scene(dim=2, dx=0.01, gravity=(0, -9.81, 0), model=ws.Model(c0=20.0))
    scene.add_fluid_box((0, 0), (1, 0.5), pressure="hydrostatic")
    scene.add_wall_box((0, 0), (2, 1), slip="free")        # an open-top tank
    scene.build()                                           # -> ParticleSet (numpy arrays)

The builder is this module; what it uses has its own: the lattice (lattice.py), the inputs (scene_inputs.py), the
walls (walls.py), the open boundaries (open_boundary.py), the geometry, size and start checks (scene_checks.py) and
the arrays it builds (particle_set.py).
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from warp_sph.kernels.enums import Kind

from . import scene_checks as checks
from .errors import ConfigError
from .lattice import lattice_box, lattice_count
from .model import Model
from .open_boundary_setup import (
    OpenBoundary,
    inlet_buffer_particles,
    inlet_site_phases,
    inlet_speeds,
    parse_direction,
    tait_density,
)
from .particle_set import ParticleSet
from .scene_inputs import as_points, as_vector, check_constant_velocity, eval_field
from .wall_geometry import WallBox, WallPoints, box_faces, slip_kind, wall_lattice_count, wall_particles

__all__ = ["Scene", "ParticleSet"]


@dataclass
class _Fluid:
    """The fluid particles while build() assembles them: positions, velocities, pressures, phases, kinds and the open
    boundary of those that start in an outlet buffer (-1: none)."""

    x: np.ndarray
    v: np.ndarray
    p: np.ndarray
    phase: np.ndarray
    kind: np.ndarray = None
    obid: np.ndarray = None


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
        self.gravity = _gravity(gravity, dim)
        self.model = model if model is not None else Model()
        if not isinstance(self.model, Model):
            raise ConfigError(f"Scene.model must be a warp_sph.Model, got {type(model).__name__}")
        self.name = name
        self._fluid = []  # (points, velocity, pressure, phase)
        self._fluid_boxes = []
        self._explicit = []  # (points, what): particles placed one by one, checked for coincidence at build()
        self._walls = []  # walls.WallBox and walls.WallPoints, in the order they were added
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
        lo = as_vector(lo, self.dim, "add_fluid_box lo")
        hi = as_vector(hi, self.dim, "add_fluid_box hi")
        if np.any(hi[: self.dim] - lo[: self.dim] < self.dx):
            raise ConfigError(f"add_fluid_box: empty box lo={lo[:self.dim]} hi={hi[:self.dim]} for dx={self.dx}: no particle "
                              "fits (resolution too coarse for this box, or the scene's lengths leave it no room)")
        self._check_count(lattice_count(lo, hi, self.dx, self.dim),
                          f"add_fluid_box {checks.box_text(lo, hi, self.dim)}")
        pts = lattice_box(lo, hi, self.dx, self.dim)
        if isinstance(pressure, str) and pressure == "hydrostatic":
            top = self._box_top(lo, hi)
            g = self.gravity
            rho = self.model.rho0 if phase == 0 else self.model.phases[phase - 1].rho0
            pressure = lambda X, top=top, g=g, rho=rho: rho * ((X - top) @ g)  # noqa: E731
        elif isinstance(pressure, str):
            raise ConfigError(f"add_fluid_box pressure must be None, a number, 'hydrostatic' or a function, got {pressure!r}")
        check_constant_velocity(velocity, self.dim, "add_fluid_box velocity")
        self._fluid.append((pts, velocity, pressure, phase))
        self._fluid_boxes.append((lo, hi))
        return len(pts)

    def add_fluid_particles(self, x, velocity=None, pressure=None, phase=0):
        """Add fluid particles at explicit positions x (N, dim or 3); phase: an id, or an (N,) array of ids."""
        pts = as_points(x, self.dim, "add_fluid_particles x")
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
            check_constant_velocity(velocity, self.dim, "add_fluid_particles velocity")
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

    # ------------------------------------------------------------------ walls (walls.py)
    def add_wall_box(self, lo, hi, thickness_layers=None, slip="free", faces="tank", velocity=None):
        """Dummy wall particles (Adami 2012) lining the box [lo, hi] from outside.

        faces: "tank" (every face but the top, i.e. the one against gravity), "all", or a list such as ["-y", "+y"].
        slip: "free" or "no-slip".  Faces along periodic axes are skipped.
        velocity: None (at rest), a vector or f(X) -> V: the prescribed velocity of these wall particles (a moving
        plate or lid; call once per face for walls that move differently).  Continuity takes the wall-normal part of
        it (a sliding wall neither compresses nor expands the fluid), the viscous term all of it.
        """
        lo = as_vector(lo, self.dim, "add_wall_box lo")
        hi = as_vector(hi, self.dim, "add_wall_box hi")
        if np.any(hi[: self.dim] <= lo[: self.dim]):
            raise ConfigError(f"add_wall_box: empty box lo={lo[:self.dim]} hi={hi[:self.dim]}")
        kind = slip_kind(slip)
        if thickness_layers is not None and (not isinstance(thickness_layers, int) or thickness_layers < 1):
            raise ConfigError(f"add_wall_box thickness_layers must be a positive integer, got {thickness_layers!r}")
        fl = box_faces(faces, self.dim, self.gravity)
        check_constant_velocity(velocity, self.dim, "add_wall_box velocity")
        self._walls.append(WallBox(lo, hi, thickness_layers, kind, fl, velocity))

    def add_wall_particles(self, x, slip="free", velocity=None, mirror=None):
        """Dummy wall particles at explicit positions (N, dim or 3), optionally with a prescribed wall velocity and
        `mirror`: the offset (N, 3) from each particle to its mirror image through the wall surface (used for the
        no-slip velocity; without it Adami's extrapolated velocity is used)."""
        pts = as_points(x, self.dim, "add_wall_particles x")
        self._explicit.append((pts, "add_wall_particles"))
        self._walls.append(WallPoints(pts, slip_kind(slip), velocity, mirror))

    # ------------------------------------------------------------------ open boundaries (docs/open-boundaries.md)
    def _section(self, lo, hi, direction, name):
        axis, sign = parse_direction(direction, self.dim, name)
        lo = as_vector(lo, self.dim, f"{name} lo")
        hi = as_vector(hi, self.dim, f"{name} hi")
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
            clo = as_vector(core_lo, self.dim, "add_inlet core_lo").tolist()
            chi = as_vector(core_hi, self.dim, "add_inlet core_hi").tolist()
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

    # ------------------------------------------------------------------ domain
    def set_periodic(self, x=False, y=False, z=False):
        """Periodic axes. The periodic box is the domain (set_domain) or, if unset, the union of the fluid boxes."""
        if z and self.dim == 2:
            raise ConfigError("set_periodic: z cannot be periodic in 2D")
        self.periodic = [bool(x), bool(y), bool(z)]

    def set_domain(self, lo, hi):
        """Domain box: particles leaving it stop the run; along periodic axes it is the periodic box."""
        lo = as_vector(lo, self.dim, "set_domain lo")
        hi = as_vector(hi, self.dim, "set_domain hi")
        if np.any(hi[: self.dim] <= lo[: self.dim]):
            raise ConfigError(f"set_domain: empty domain lo={lo[:self.dim]} hi={hi[:self.dim]}")
        self.domain = (lo, hi)

    # ------------------------------------------------------------------ build
    def smoothing_length(self):
        return self.model.smoothing_length(self.dim, self.dx)

    def build(self) -> ParticleSet:
        """The ParticleSet of the scene: fluid (its density from its pressure), walls, inlet buffers; the Model's
        c0 and U_max estimated where unset (docs/model.md#sound-speed).  Its geometry is checked first
        (scene_checks.py)."""
        if not self._fluid:
            raise ConfigError("the scene has no fluid particles (add_fluid_box or add_fluid_particles)")
        dim, dx = self.dim, self.dx
        h = self.smoothing_length()
        R = 2.0 * h
        n_layers = int(math.ceil(R / dx - 1e-9))
        checks.check_boxes(checks.Layout(self.name, dim, dx, self.periodic, self.domain, self._fluid_boxes,
                                         self._walls), n_layers)
        self._check_count(sum(len(f[0]) for f in self._fluid) + wall_lattice_count(self._walls, R, dx, dim),
                          "the scene")
        fluid = self._fluid_fields()
        model = self._estimated_model(fluid)
        fluid = self._outlet_buffers(fluid)
        inl = self._open_particles(model)
        wx, wk, wv, wm = wall_particles(self._walls, n_layers, dx, dim, self.periodic)
        ix = np.concatenate([o[0] for o in inl]) if inl else np.zeros((0, 3))
        allx = np.concatenate([fluid.x, wx, ix])
        dlo, dhi = self._domain_box(allx, R)
        period = np.zeros(3)
        for a in range(dim):
            if self.periodic[a]:
                period[a] = dhi[a] - dlo[a]
        checks.check_period(self.name, self.periodic, period, dim, dx, R)
        # wrap particles into the periodic box and check all are in the domain
        for a in range(dim):
            if period[a] > 0:
                allx[:, a] = dlo[a] + np.mod(allx[:, a] - dlo[a], period[a])
        checks.check_coincident(self.name, self._explicit, allx, dlo, period, dim, dx)
        checks.check_inside(self.name, allx, dlo, dhi, dim)
        return self._particle_set(model, fluid, (wx, wk, wv, wm), inl, allx, (dlo, dhi, period), h)

    def _fluid_fields(self) -> _Fluid:
        """Positions, velocities (z = 0 in 2D), pressures and phases of every fluid particle added."""
        fv, fp, fph = [], [], []
        for pts, vel, pres, ph in self._fluid:
            fv.append(eval_field(vel, pts, 3, "velocity", self.dim))
            fp.append(eval_field(pres, pts, 1, "pressure", self.dim)[:, 0])
            fph.append(np.broadcast_to(np.asarray(ph, np.int32), (len(pts),)))
        fluid = _Fluid(np.concatenate([f[0] for f in self._fluid]), np.concatenate(fv), np.concatenate(fp),
                       np.concatenate(fph).astype(np.int32))
        if self.dim == 2:
            fluid.v[:, 2] = 0.0
        return fluid

    def _estimated_model(self, fluid: _Fluid) -> Model:
        """The Model with c0 and U_max estimated where unset (docs/model.md#sound-speed)."""
        model, dx, dim = self.model, self.dx, self.dim
        g = self.gravity
        zs = fluid.x @ (-g / max(np.linalg.norm(g), 1e-30)) if np.any(g) else None
        H = float(zs.max() - zs.min() + dx) if zs is not None else 0.0
        gmag = float(np.linalg.norm(g))
        umax0 = float(np.max(np.linalg.norm(fluid.v, axis=1))) if len(fluid.v) else 0.0
        for ob in self._open:
            if ob.kind == "inlet":
                umax0 = max(umax0, float(np.max(np.abs(inlet_speeds(ob, inlet_buffer_particles(ob, dx, dim))))))
        U_ref = max(umax0, math.sqrt(2.0 * gmag * H))
        changes = {}
        if model.c0 is None:
            p0 = fluid.p[fluid.phase == 0]  # c0 of phase 0 from its own pressures (further phases: x 4.3)
            pmax = float(np.max(np.abs(p0))) if p0.size else 0.0
            c0 = 10.0 * max(umax0, math.sqrt(gmag * H), math.sqrt(pmax / model.rho0))
            if c0 <= 0:
                raise ConfigError("Model.c0 is not set and cannot be estimated (no velocity, gravity or pressure)")
            changes["c0"] = c0
        if model.U_max is None:
            changes["U_max"] = U_ref if U_ref > 0 else 0.1 * (changes.get("c0") or model.c0)
        return model.replace(**changes) if changes else model

    def _outlet_buffers(self, fluid: _Fluid) -> _Fluid:
        """Fluid past an outlet plane starts in its buffer (kind OUTLET, obid the outlet); beyond the buffer it is
        dropped."""
        dim, dx, x = self.dim, self.dx, fluid.x
        kind = np.full(len(x), Kind.FLUID, np.int32)
        obid = np.full(len(x), -1, np.int32)
        keep = np.ones(len(x), bool)
        for b, ob in enumerate(self._open):
            if ob.kind != "outlet":
                continue
            slo, shi = ob.section_bounds()
            inside = np.all((x[:, :dim] >= slo[:dim]) & (x[:, :dim] <= shi[:dim]), axis=1)
            s = (x[:, ob.axis] - ob.plane) * ob.sign
            buf = inside & (s > 0) & (s <= ob.length(dx)) & (kind == Kind.FLUID)
            kind[buf] = Kind.OUTLET
            obid[buf] = b
            keep &= ~(inside & (s > ob.length(dx)))
        if np.all(keep):
            return _Fluid(fluid.x, fluid.v, fluid.p, fluid.phase, kind, obid)
        return _Fluid(fluid.x[keep], fluid.v[keep], fluid.p[keep], fluid.phase[keep], kind[keep], obid[keep])

    def _open_particles(self, model):
        """Inlet buffer particles: (x, v, rhop, mass, phase, obid)."""
        out = []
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

    def _domain_box(self, allx, R):
        """(lo, hi) of the domain: the one set, else the particles' box with room around it (along periodic axes
        the union of the fluid boxes); z = 0 in 2D."""
        if self.domain is not None:
            dlo, dhi = self.domain[0].copy(), self.domain[1].copy()
        else:
            plo, phi = allx.min(axis=0), allx.max(axis=0)
            ext = np.maximum(phi - plo, self.dx)
            dlo = plo - (0.5 * ext + 4 * R)
            dhi = phi + (0.5 * ext + 4 * R)
            if self._fluid_boxes:
                blo = np.min([b[0] for b in self._fluid_boxes], axis=0)
                bhi = np.max([b[1] for b in self._fluid_boxes], axis=0)
                for a in range(3):
                    if self.periodic[a]:
                        dlo[a], dhi[a] = blo[a], bhi[a]
        if self.dim == 2:
            dlo[2], dhi[2] = 0.0, 0.0
        return dlo, dhi

    def _particle_set(self, model, fluid, walls, inl, allx, box, h) -> ParticleSet:
        """The arrays: the fluid's density from its pressure (inverse Tait EOS, docs/model.md#eos), mass = rho dx^n;
        walls at rest density (phase 0); the inlet buffers as built."""
        dim, dx = self.dim, self.dx
        wx, wk, wv, wm = walls
        dlo, dhi, period = box
        nf = len(fluid.x)
        consts = np.array(model.phase_constants(), dtype=np.float64)  # (rho0, c0, gamma, mu) per phase
        rho0, c0, g = consts[fluid.phase, 0], consts[fluid.phase, 1], consts[fluid.phase, 2]
        rho_f = tait_density(fluid.p, rho0, c0, g, what="initial pressure")
        checks.check_initial_density(rho_f / rho0, fluid.p, fluid.phase, consts, model)
        rho0 = model.rho0  # walls: phase 0
        vol = dx**dim
        cat = lambda k, empty: np.concatenate([o[k] for o in inl]) if inl else empty  # noqa: E731
        ni = sum(len(o[0]) for o in inl)
        rhop = np.concatenate([rho_f - consts[fluid.phase, 0], np.zeros(len(wx)), cat(2, np.zeros(0))])
        mass = np.concatenate([rho_f * vol, np.full(len(wx), rho0 * vol), cat(3, np.zeros(0))])
        kind = np.concatenate([fluid.kind, wk, np.full(ni, Kind.INLET, np.int32)])
        v = np.concatenate([fluid.v, wv, cat(1, np.zeros((0, 3)))])
        phase = np.concatenate([fluid.phase, np.zeros(len(wx), np.int32), cat(4, np.zeros(0, np.int32))])
        obid = np.concatenate([fluid.obid, np.full(len(wx), -1, np.int32), cat(5, np.zeros(0, np.int32))])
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

    # ------------------------------------------------------------------ size
    def _check_count(self, n, what):
        """Refuse, before allocating, a particle count beyond what this machine's memory holds (max_particles,
        default: the available host memory over scene_checks.HOST_BYTES_PER_PARTICLE)."""
        checks.check_count(self.name, n, what, self.dx, self.max_particles)


def _gravity(gravity, dim):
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
    return g
