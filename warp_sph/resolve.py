"""resolve(model, particles): a scene's intent (a Model, a ParticleSet) turned into the numbers the run uses.

One place for what used to be derived again by the solver (the acoustic signal speed of the time step), the CLI
(its time-step estimate) and the Simulation (the fixed-dt CFL check): per-phase constants, the largest c0, the
acoustic signal speed, the time-step limits known before the first step and the estimate from them.  A scene's own
choice of c0 (from its Mach number, say) is its intent and stays in the scene; Scene.build fills in a c0 the scene
left unset (docs/model.md#sound-speed) before anything here runs."""
from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ConfigError
from .model import BACKGROUND_FRACTION, CFL_ACOUSTIC_MAX, GAS_LIQUID_RATIO


@dataclass(frozen=True)
class Resolved:
    """The numbers of one run.  phases: (rho0, c0, gamma, mu) per phase id; c0_max: the largest c0 of the phases;
    acoustic_speed: the signal speed of the acoustic limit (docs/model.md#time-step; acoustic_speed below);
    h: smoothing length [m]; dt_limits: {name: dt [s]} known before the first step; dt_estimate: (dt [s], what limits
    it)."""

    phases: tuple
    c0_max: float
    acoustic_speed: float
    h: float
    dt_limits: dict
    dt_estimate: tuple


def acoustic_speed(m) -> float:
    """Signal speed of the acoustic time-step limit (docs/model.md#time-step): c0 of a single phase; with several phases
    under the seed's pressure sum over both phases (two_phase_step "pair") also c_chi sqrt(rho0_chi / rho0_chi')
    for every pair of phases: a light particle i next to a heavy one j feels p_j / rho_i while j's density answers rho_j
    div(u_i), so the pair oscillates at c_j sqrt(rho_j / rho_i) / h (29 c0_w for water and air).  Measured on the
    two-layer tank at rest (g = 0, H/dx = 20): with the c0_max step (6e-4 s) the interface blows up within 0.04 s; with
    dt <= 9e-5 s (h / 1109 m/s) it holds."""
    consts = m.phase_constants()
    c = max(k[1] for k in consts)
    if m.n_phases > 1 and two_phase_step(m) == "pair":
        c = max(c, max(a[1] * math.sqrt(a[0] / b[0]) for a in consts for b in consts))
    return float(c)


def two_phase_step(m) -> str:
    """The acoustic limit of a multiphase run (Model.two_phase_dt): "pair" = the light-heavy pair rule above,
    "acoustic" = c0 of the fastest phase (the single-phase scheme's Courant number).  "auto": "acoustic" under the
    impedance-weighted cross-phase coupling (interface_pressure "impedance", docs/multiphase-step.md: the pair mode is gone, see
    docs/multiphase-step.md), "pair" under the seed's sum "switch" (where the c0_max step blows up), and "acoustic"
    under "weighted" (as before the impedance coupling)."""
    if m.two_phase_dt != "auto":
        return m.two_phase_dt
    return "pair" if m.interface_pressure == "switch" else "acoustic"


def _dt_limits(model, h, c_signal) -> dict:
    """The limits known before the first step (docs/model.md#time-step): acoustic cfl_acoustic h / c (c:
    acoustic_speed), molecular viscous cfl_visc h^2 / max(mu / rho0) and, for the classical and Molteni diffusion,
    cfl_delta h^2 / (delta h c0).  The force, Smagorinsky and LES-diffusion limits are only known during the run and can
    make dt smaller."""
    out = {"acoustic limit": model.cfl_acoustic * h / c_signal}
    nu = max(mu / rho0 for rho0, _, _, mu in model.phase_constants())
    if nu > 0.0:
        out["viscous limit"] = model.cfl_visc * h * h / nu
    if model.density_diffusion in ("classical", "molteni") and model.delta > 0.0:
        out["density-diffusion limit"] = model.cfl_delta * h / (model.delta * model.c0)
    return out


def _estimate(model, limits) -> tuple:
    if model.dt is not None:
        dt, what = model.dt, "fixed dt"
    else:
        dt, what = min((v, k) for k, v in limits.items())
    if model.dt_max is not None and model.dt_max < dt:
        dt, what = model.dt_max, "dt_max"
    return dt, what


def resolve(model, particles) -> Resolved:
    """The Resolved numbers of `model` on `particles` (a ParticleSet, or anything with the smoothing length h)."""
    h = float(particles.h)
    phases = tuple(model.phase_constants())
    c_signal = acoustic_speed(model)
    limits = _dt_limits(model, h, c_signal)
    return Resolved(phases, _c0_max(model), c_signal, h, limits, _estimate(model, limits))


def upper_density_bounds(model) -> list:
    """The blow-up detector's upper bound on rho/rho0_chi per phase: Model.rho_ratio_bounds[1] for phase 0, and for a
    further phase the density ratio its own equation of state reaches at the pressure of phase 0's bound (air is
    compressed by the water's pressure: at phase 0's ratio it is a physical pocket under an impact, not a blow-up)."""
    consts = model.phase_constants()
    hi = float(model.rho_ratio_bounds[1])
    rho0, c0, gam, _ = consts[0]
    p_hi = rho0 * c0 * c0 / gam * (hi**gam - 1.0)  # Tait (docs/model.md#eos)
    out = [hi]
    for r, c, g, _ in consts[1:]:
        out.append(max(hi, (1.0 + p_hi * g / (r * c * c)) ** (1.0 / g)))
    return out


def background_pressure(model, pset) -> float:
    """The pressure level p_b of the pair forces [Pa] (Model.background_pressure; docs/multiphase-step.md#background).
    "auto": BACKGROUND_FRACTION max(rho_max |g| L_g, rho_max U_max^2) for an enclosed gas-liquid flow (density ratio >=
    GAS_LIQUID_RATIO) under the impedance interface (no free surface, no open boundary: its pressure level is free),
    L_g the walls' extent along g (the domain's without walls); else 0.  Two liquids (Rayleigh-Taylor, 1.8) get none:
    the level stiffens the lattice against shear (RT L/30 0.957 of the theory with it, 0.979 without)."""
    import numpy as np

    from warp_sph.kernels.enums import WALL_KINDS

    if model.background_pressure != "auto":
        return float(model.background_pressure)
    rhos = [c[0] for c in model.phase_constants()]
    rho_max = max(rhos)
    if (model.n_phases < 2 or model.interface_pressure != "impedance" or model.free_surface or pset.open_boundaries
            or rho_max < GAS_LIQUID_RATIO * min(rhos)):
        return 0.0
    g = np.asarray(pset.gravity, np.float64)
    gn = float(np.linalg.norm(g))
    walls = np.isin(np.asarray(pset.kind), WALL_KINDS)
    x = np.asarray(pset.x, np.float64)[walls] if np.any(walls) else np.array([pset.domain_lo, pset.domain_hi], float)
    L_g = float(np.ptp(x @ (g / gn))) if gn > 0 else 0.0  # of the walls (or the domain): the same after a restart
    U = float(model.U_max or 0.0)
    return BACKGROUND_FRACTION * max(rho_max * gn * L_g, rho_max * U * U)


def _c0_max(model) -> float:
    return float(max(c for _, c, _, _ in model.phase_constants() if c is not None))


MACH_START_MAX = 0.5  # a fluid particle starting faster than this fraction of its phase's c0 is refused


def check_initial_mach(pset, phases):
    """ConfigError naming c0 and the Mach number when a fluid particle starts at |u| > MACH_START_MAX c0 of its phase
    (weakly-compressible SPH assumes Ma <~ 0.1; at Ma ~ 1 the first step blows up without saying why)."""
    import numpy as np

    from warp_sph.kernels.enums import Kind

    fluid = np.asarray(pset.kind) == Kind.FLUID
    if not np.any(fluid):
        return
    speed = np.linalg.norm(np.asarray(pset.v, dtype=np.float64)[fluid], axis=1)
    ph = np.asarray(pset.phase)[fluid]
    for c, (_rho0, c0, _gamma, _mu) in enumerate(phases):
        sel = ph == c
        if c0 is None or not np.any(sel):
            continue
        u = float(speed[sel].max())
        if u > MACH_START_MAX * c0:
            raise ConfigError(
                f"the initial speed {u:.4g} m/s of phase {c} is Mach {u / c0:.3g} against its c0 = {c0:.4g} m/s: "
                f"weakly-compressible SPH needs Mach <~ 0.1 (set c0 >= {10 * u:.4g} m/s, or U_max to the flow's speed "
                f"so that the scene derives c0 from it); above Mach {MACH_START_MAX} the run is refused")


def check_fixed_dt(model, h: float):
    """ConfigError naming Model.dt when a fixed step is above the acoustic CFL limit of the scheme at smoothing
    length h (docs/model.md#time-step: dt <= cfl h / c0, with the largest c0 of the phases), unless dt_unsafe is set."""
    if model.dt is None or model.dt_unsafe:
        return
    c0 = _c0_max(model)
    courant, cmax = model.dt * c0 / h, CFL_ACOUSTIC_MAX[model.integrator]
    if courant > cmax:
        raise ConfigError(
            f"Model.dt={model.dt:.4g} s is CFL-unsafe for integrator {model.integrator!r}: its acoustic Courant "
            f"number dt c0/h = {courant:.3g} (c0 = {c0:.4g} m/s, h = {h:.4g} m) is above the maximum {cmax}, i.e. "
            f"dt <= {cmax * h / c0:.3g} s; leave dt unset for the adaptive step (or set dt_unsafe=True to run it "
            "anyway)")
