"""Model: the static physics description (switches and constants) of a run, validated on construction.

The model, every field and the reason for its default: docs/model.md#fields; where the sources disagree or are
silent the choice is a parameter (docs/model.md#choices), and a default chosen by measurement has its record in
docs/decisions/.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError

DENSITY_DIFFUSION = ("les", "classical", "molteni", "none")
SHIFTING = ("sun2019", "none")
SGS_MODELS = ("smagorinsky", "sigma")
VISCOUS_OPERATORS = ("delta_sph", "morris")
INTEGRATORS = {"rk4": 4, "rk2": 2, "euler": 1}
# largest acoustic Courant numbers (dt c0 / h) we accept per scheme; above them the run is refused as CFL-unsafe
# rk2: 1.0 blew up the hydrostatic tank once the nu^delta cap (docs/decisions/001-nu-delta-cap.md) stopped the delta
# limit from binding (docs/decisions/016-rk2-courant-0.5.md)
CFL_ACOUSTIC_MAX = {"rk4": 2.0, "rk2": 0.5, "euler": 0.5}
H_FACTOR_DEFAULT = 2.0  # h / dx in 2D and 3D (decision 020)
H_FACTOR_MIN = 1.0  # h >= dx: below it the Wendland C2 support (2h) holds too few neighbours (2D: < 12) for the sums


MAX_PHASES = 4
# options removed because no measurement kept them (docs/model.md#removed), with the behaviour the model keeps: a
# stored model (a snapshot's) that set one otherwise is refused, not run as another model
REMOVED_FIELDS = {"pst_spacing": "initial", "shifting_terms_form": "sum", "shifting_walls_in_sum": True,
                  "interface_repulsion": "seed"}
# fields added after records were written without them, with the behaviour those records ran with: a stored model
# (a snapshot's) that lacks one restarts as it ran
ADDED_FIELDS = {"background_pressure": 0.0}
GAS_LIQUID_RATIO = 10.0  # "auto" background pressure only where rho_max / rho_min reaches this (a gas phase)
BACKGROUND_FRACTION = 0.05  # "auto" background pressure = this x the heavy phase's pressure scale (resolve.py)
C0_AIR_FACTOR = 4.3  # default c0 of a further phase = 4.3 c0 of phase 0 (docs/model.md#sound-speed)


def _is_real(v) -> bool:
    """A real number of any type (int, float, numpy scalar), not a bool."""
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


@dataclass(frozen=True)
class Phase:
    """A further fluid phase (phase id 1, 2, ...; phase 0 is the Model's own rho0, c0, gamma, mu).

    c0 None = 4.3 times the c0 of phase 0 (docs/model.md#sound-speed, the seed's air–water runs)."""

    name: str = "air"
    rho0: float = 1.2
    c0: float | None = None
    gamma: float = 1.4
    mu: float = 1.8e-5

    def __post_init__(self):
        for n in ("rho0",):
            v = getattr(self, n)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ConfigError(f"Phase.{n} must be a positive finite number, got {v!r}")
        if self.c0 is not None and (not isinstance(self.c0, (int, float)) or not math.isfinite(self.c0) or self.c0 <= 0):
            raise ConfigError(f"Phase.c0 must be a positive finite number or None, got {self.c0!r}")
        if not isinstance(self.gamma, (int, float)) or self.gamma < 1.0:
            raise ConfigError(f"Phase.gamma must be >= 1, got {self.gamma!r}")
        if not isinstance(self.mu, (int, float)) or not math.isfinite(self.mu) or self.mu < 0:
            raise ConfigError(f"Phase.mu must be a non-negative finite number, got {self.mu!r}")


AIR = Phase()


@dataclass(frozen=True)
class Model:
    """Physics switches and constants of a single-phase delta-LES-SPH run (SI units)."""

    # fluid (docs/model.md#constants, #eos)
    rho0: float = 1000.0
    c0: float | None = None  # speed of sound; scenes set it from 10 max(U, sqrt(gH)) (docs/model.md#sound-speed)
    gamma: float = 7.0
    mu: float = 0.0  # dynamic viscosity [Pa s]
    # kernel (docs/model.md#kernel): h = h_factor dx; default 2.0 (R = 4 dx) in 2D and 3D (decision 020; the paper's
    # 3D runs: 1.5, R = 3 dx, which the davinci_jet scene sets)
    h_factor: float | None = None
    # density diffusion (docs/model.md#density-diffusion): "les" (eq. 3), "classical" (delta h c0, Antuono 2012),
    # "molteni" (delta h c0 with the un-renormalised psi_ji = 2 (rho_j - rho_i) r_ji/|r_ji|^2 of Molteni & Colagrossi
    # 2009: a baseline that drifts in hydrostatics, tests/stability) or "none"
    density_diffusion: str = "les"
    delta: float = 0.1  # classical delta
    kappa_psi: float = 2.0  # factor of psi_ji (docs/model.md#density-diffusion)
    C_delta: float = 6.0  # nu^delta = (C_delta l)^2 ||D||
    C_S: float = 0.0  # Smagorinsky constant; 0 (the default, decision 020) switches mu^T off; the paper: 0.18
    # subgrid model of mu^T = rho0 (C l)^2 D_sgs: "smagorinsky" (seed eq. 4: D_sgs = ||D||, C = C_S) or "sigma"
    # (Nicoud et al. 2011: D_sgs from the singular values of grad u, C = C_sigma; zero in 2D flows, pure shear and
    # solid rotation, so a laminar flow the particles resolve keeps its viscosity).  C_sigma = 1.5: Nicoud's 1.35
    # for his C_S = 0.165, scaled to our C_S = 0.18
    sgs_model: str = "smagorinsky"
    C_sigma: float = 1.5
    les_length: float | None = None  # filter length l [m]; default: the kernel support radius R
    # readings of nu^delta (docs/decisions/001-nu-delta-cap.md).  delta_length_dx = l_delta / dx, the length in
    # nu^delta = (C_delta l_delta)^2 ||D|| (None: l_delta = l, as in mu^T).  delta_cap: nu^delta <= delta_cap h c0
    # (c0 of phase 0; None = no cap, the seed's printed eq. 3).  Default 0.1, the classical delta-SPH level, by
    # measurement (decision 001): with the printed reading dt_delta = cfl_delta / (4 C_delta^2 max||D||) whatever the
    # resolution, and the davinci_jet proxy (H_J/dx = 5) ran at dt 2.6e-4 s before impact and collapsed below
    # 6.7e-5 s at it (acoustic 2.2e-3 s); with the cap it runs at the acoustic dt through the impact and the
    # validation cases pass as before
    delta_length_dx: float | None = None
    delta_cap: float | None = 0.1
    # viscous operator: "delta_sph" = eq. (4), K (mu + mu^T) pi_ij grad W (angular-momentum conserving);
    # "morris" = Morris 1997 Laplacian (exact on a lattice; eq. 4 is 4% weak at h = 2 dx for a unidirectional shear).
    # Either way the fluid-wall pairs of no-slip walls take the Morris form (their extrapolated velocity is built for it)
    viscous_operator: str = "delta_sph"
    # pressure (eq. 5)
    tensile_switch: bool = True
    # pressure pair force in the free-surface band (lambda_i < lambda_candidate), docs/model.md#surface-band and
    # docs/decisions/003-surface-pressure-plus.md:
    #   "switch": p_j + |p_i| as in the interior (the seed) - a surface particle whose pressure turns negative is
    #             pushed out by its neighbours, a runaway measured on the 2D dam break and the rotating patch;
    #   "plus":   p_j + p_i (Sun 2018), the default.
    surface_pressure: str = "plus"
    # which particles form that band: "lambda" = lambda_i < lambda_candidate; "detected" = the particles Marrone's
    # detection classes as surface, vicinity (within one support of a surface particle) or splash - Sun 2018's
    # free-surface region, which also holds particles two or three rows in whose lambda is above lambda_candidate
    # (needs shifting and free_surface, which run the detection); "auto" = "detected" where the detection runs, else
    # "lambda".  Default "auto" by measurement: a 2D water slug at 4 m/s into a pool (tests/stability) blows up with
    # the lambda band (slug width / dx = 20 at t = 0.37 s, in the sheet running up the tank wall; 40 at 0.22 s;
    # C_ac 1.0 as well) - a vicinity particle in tension is pushed out of the fluid by -|p_i| sum grad W V_j, its
    # density falls further - and runs with the detected band (to 1.0 s and 0.6 s)
    surface_band: str = "auto"
    # particle shifting (docs/model.md#shifting)
    shifting: str = "sun2019"
    shifting_every_stage: bool = True
    U_max: float | None = None  # reference maximum speed for the PST; scenes set it
    R_pst: float = 0.2
    n_pst: float = 4.0  # dr in the correction term R (W_ij / W(dr))^n is the lattice spacing (Sun 2019)
    free_surface: bool = True  # Marrone detection + projection of du (off for fully periodic or enclosed flows)
    # surface and vicinity particles (docs/model.md#shifting-near-surface): "zero" = no shifting within one support of
    # the free surface (TrixiParticles' open-boundary variant) or "project" = Sun 2017/2019 projection.  "zero" by
    # measurement (docs/decisions/005-no-shifting-at-the-surface.md): hydrostatic tank to t sqrt(g/H) = 100 holds
    # (p 0.9988, drift 0.10 dx) where "project" settles (p 0.958, drift 0.73 dx); dam-break front within 0.27 a of
    # the experiments (0.24 a with "project")
    shifting_surface: str = "zero"
    lambda_surface: float = 0.2
    lambda_candidate: float = 0.75
    lambda_splash: float = 0.4
    # M2 = div(rho u (x) du) and C2 = sum (rho_j du_j + rho_i du_i).grad W V_j, the seed's consistent-PST terms
    # (docs/model.md#shifting-terms).  Default off by measurement (docs/decisions/006-consistent-shifting-terms-off.md):
    # with them the hydrostatic tank to t sqrt(g/H) = 100 drifts (H/dx = 40, H100: p_bottom 1.032 rho g H, surface
    # 0.76 dx down, E_k 8e-5 MgH; H/dx = 30, CPU: 0.990, 0.23 dx, E_k 1.3e-5), in the sum and the difference form
    # alike; without them it holds (1.006, 0.019 dx, 1.2e-6; CPU 30: 1.0065, 0.014 dx).  Dam break 40 (0.273 a vs
    # 0.269 a), rotating patch 30^2 and Taylor-Green 48^2 (0.74% vs 0.70%) pass either way; C2 off with M2 on made
    # Taylor-Green worse (1.6%).  shifting_c2=False keeps M2 without C2.
    shifting_terms: bool = False
    shifting_c2: bool = True
    # M3 = -rho u div(du), the other half of M2's quasi-Lagrangian pair (docs/model.md#shifting-terms).  Off by
    # measurement (docs/decisions/019-m3-off-with-m2.md): alone it rescales u by -div(du) dt, an energy source (3D
    # Taylor-Green 24^3 LES off: E_k rises from t = 0.25 to 0.75; the H_J/dx = 20 jet: 8.9 m/s at 1.0 s against the
    # free-fall 4.0 m/s); shifting_terms=True with shifting_m3=True is the complete pair
    shifting_m3: bool = False
    renormalise_velocity_gradient: bool = True  # L_i in grad u (docs/model.md#operators)
    # walls (docs/model.md#walls, docs/decisions/008-wall-pressure-clamp.md): lower bound of the extrapolated wall
    # pressure.  0 stops walls above a free surface from sucking fluid (the hydrostatic correction extrapolates
    # negative pressure into the air); None = unbounded, for enclosed flows with negative gauge pressure.
    wall_pressure_min: float | None = 0.0
    # time integration (docs/model.md#time-integration)
    integrator: str = "rk4"
    cfl_acoustic: float = 1.0
    cfl_force: float = 0.25
    cfl_visc: float = 0.125
    # coefficient of the delta-diffusion limit dt <= cfl_delta h^2 / max nu^delta (docs/decisions/002-cfl-delta.md).
    # 0.25: the 2D dam break with the LES term blew up at 1.0 and ran at 0.3 (RK4; docs/model.md#time-step)
    cfl_delta: float = 0.25
    dt: float | None = None  # fixed time step (disables the adaptive limits); None = adaptive
    dt_max: float | None = None
    # a fixed dt whose acoustic Courant number dt max(c0)/h exceeds CFL_ACOUSTIC_MAX is refused as CFL-unsafe at the
    # start of a run (check_fixed_dt); dt_unsafe=True runs it anyway (the blow-up detector's own tests)
    dt_unsafe: bool = False
    # blow-up detection
    rho_ratio_bounds: tuple = (0.8, 1.25)
    # multiphase (docs/model.md#multiphase, #sums, docs/multiphase.md): further phases (ids 1, 2, ...), and
    # the interface repulsion eps_chi of seed eq. (6), implemented repulsive (docs/model.md#multiphase).  With no
    # further phase no multiphase code is compiled.
    phases: tuple = ()
    interface_epsilon: float = 0.05
    # pressure force of a pair across the phase interface: "switch" = p_j + |p_i| as within a phase (the seed's sum
    # over all); "weighted" = Hu & Adams 2006 density-weighted pressure 2 (rho_j p_i + rho_i p_j)/(rho_i + rho_j).
    # eq. (6) is eps (|p_i| + |p_j|).  Under the paper's sum ("switch", decision 014) the interface holds flat within
    # 0.1 dx to t sqrt(g/H) = 10 at the pair rule's step; the weighted pressure with a weighted eq. (6) let it grow.
    # Default "impedance" by measurement (docs/decisions/021-impedance-interface-by-default.md: the two-layer tank to
    # t sqrt(g/H) = 50 at the single-phase Courant number with the background pressure below)
    interface_pressure: str = "impedance"
    # "impedance" (docs/multiphase-step.md): a cross-phase pair takes F^p = 2 p* = 2 (z_j p_i + z_i p_j) /
    # (z_i + z_j) and C1 weighted by 2 z_j / (z_i + z_j) (z = rho0 c0 of the phase): the acoustic interface state
    # without its dissipation (Rezavand, Zhang & Hu 2020; SPHinXsys NoRiemannSolver), energy-consistent.
    # two_phase_dt: the acoustic time-step limit with several phases, "pair" = c_chi sqrt(rho_chi/rho_chi') (the
    # light-heavy pair rule, resolve.acoustic_speed), "acoustic" = c0 of the fastest phase, "auto" = acoustic unless
    # interface_pressure is "switch" (resolve.two_phase_step)
    two_phase_dt: str = "auto"
    # the tensile switch in the further phases: "all" (the seed), "first" (phase 0 only; the others take p_j + p_i),
    # "auto" = "first" under interface_pressure "impedance" (solver.switch_further_phases)
    tensile_switch_phases: str = "auto"
    # the pressure level p_b of the pair forces [Pa] (docs/multiphase-step.md#background, decision 021): the momentum
    # pairs and the interface repulsion (eq. 6) take p + p_b.  An enclosed flow's pressure level is free;
    # at a level near 0 a light phase gets no push off a wall from its own pressure and leaks through it.  "auto" =
    # BACKGROUND_FRACTION max(rho_max |g| L_g, rho_max U_max^2) (L_g the walls' extent along g) for a gas-liquid
    # flow (GAS_LIQUID_RATIO) under the impedance interface without free surface or open boundary, else 0; a number
    # sets it
    background_pressure: float | str = "auto"

    def __post_init__(self):
        self.validate()

    # ------------------------------------------------------------------ validation
    def validate(self):
        self._check_types()

        def positive(name, allow_none=False):
            val = getattr(self, name)
            if val is None and allow_none:
                return
            if not isinstance(val, (int, float)) or not math.isfinite(val) or val <= 0:
                raise ConfigError(f"Model.{name} must be a positive finite number, got {val!r}")

        def nonneg(name):
            val = getattr(self, name)
            if not isinstance(val, (int, float)) or not math.isfinite(val) or val < 0:
                raise ConfigError(f"Model.{name} must be a non-negative finite number, got {val!r}")

        positive("rho0")
        positive("c0", allow_none=True)
        positive("h_factor", allow_none=True)
        if self.h_factor is not None and self.h_factor < H_FACTOR_MIN:
            raise ConfigError(f"Model.h_factor={self.h_factor} gives a kernel support 2h = {2 * self.h_factor:g} dx: too few "
                              f"neighbours for the SPH sums (minimum {H_FACTOR_MIN}; default {H_FACTOR_DEFAULT})")
        positive("U_max", allow_none=True)
        positive("les_length", allow_none=True)
        positive("delta_length_dx", allow_none=True)
        positive("delta_cap", allow_none=True)
        positive("dt", allow_none=True)
        positive("dt_max", allow_none=True)
        positive("cfl_acoustic")
        positive("cfl_force")
        positive("cfl_visc")
        positive("cfl_delta")
        for n in ("mu", "delta", "kappa_psi", "C_delta", "C_S", "C_sigma", "R_pst", "n_pst"):
            nonneg(n)
        if self.sgs_model not in SGS_MODELS:
            raise ConfigError(f"Model.sgs_model must be one of {SGS_MODELS}, got {self.sgs_model!r}")
        if not (isinstance(self.gamma, (int, float)) and self.gamma >= 1.0):
            raise ConfigError(f"Model.gamma must be >= 1, got {self.gamma!r}")
        if self.density_diffusion not in DENSITY_DIFFUSION:
            raise ConfigError(f"Model.density_diffusion must be one of {DENSITY_DIFFUSION}, got {self.density_diffusion!r}")
        if self.shifting not in SHIFTING:
            raise ConfigError(f"Model.shifting must be one of {SHIFTING}, got {self.shifting!r}")
        if self.shifting_surface not in ("project", "zero"):
            raise ConfigError(f"Model.shifting_surface must be 'project' or 'zero', got {self.shifting_surface!r}")
        if self.surface_band not in ("auto", "lambda", "detected"):
            raise ConfigError(f"Model.surface_band must be 'auto', 'lambda' or 'detected', got {self.surface_band!r}")
        if self.surface_band == "detected" and (self.shifting == "none" or not self.free_surface):
            raise ConfigError("Model.surface_band='detected' needs the free-surface detection: shifting on and "
                              "free_surface=True (or use surface_band='lambda' or 'auto')")
        if self.surface_pressure not in ("switch", "plus"):
            raise ConfigError(f"Model.surface_pressure must be 'switch' or 'plus', got {self.surface_pressure!r}")
        if self.viscous_operator not in VISCOUS_OPERATORS:
            raise ConfigError(f"Model.viscous_operator must be one of {VISCOUS_OPERATORS}, got {self.viscous_operator!r}")
        if self.integrator not in INTEGRATORS:
            raise ConfigError(f"Model.integrator must be one of {tuple(INTEGRATORS)}, got {self.integrator!r}")
        cmax = CFL_ACOUSTIC_MAX[self.integrator]
        if self.cfl_acoustic > cmax:
            raise ConfigError(
                f"Model.cfl_acoustic={self.cfl_acoustic} is CFL-unsafe for integrator {self.integrator!r} "
                f"(maximum {cmax})"
            )
        if self.cfl_force > 0.5:
            raise ConfigError(f"Model.cfl_force={self.cfl_force} is CFL-unsafe (maximum 0.5)")
        if self.cfl_visc > 0.25:
            raise ConfigError(f"Model.cfl_visc={self.cfl_visc} is CFL-unsafe (maximum 0.25)")
        if self.cfl_delta > 1.0:
            raise ConfigError(f"Model.cfl_delta={self.cfl_delta} is CFL-unsafe (maximum 1.0)")
        if not isinstance(self.phases, tuple) or not all(isinstance(ph, Phase) for ph in self.phases):
            raise ConfigError(f"Model.phases must be a tuple of warp_sph.Phase, got {self.phases!r}")
        if 1 + len(self.phases) > MAX_PHASES:
            raise ConfigError(f"Model.phases: at most {MAX_PHASES - 1} further phases, got {len(self.phases)}")
        nonneg("interface_epsilon")
        if self.interface_pressure not in ("weighted", "switch", "impedance"):
            raise ConfigError(f"Model.interface_pressure must be 'weighted', 'switch' or 'impedance', got "
                              f"{self.interface_pressure!r}")
        bg = self.background_pressure
        if bg != "auto" and (isinstance(bg, bool) or not isinstance(bg, (int, float)) or not math.isfinite(bg) or bg < 0):
            raise ConfigError(f"Model.background_pressure must be 'auto' or a finite pressure >= 0 [Pa], got {bg!r}")
        if self.tensile_switch_phases not in ("auto", "all", "first"):
            raise ConfigError(f"Model.tensile_switch_phases must be 'auto', 'all' or 'first', got "
                              f"{self.tensile_switch_phases!r}")
        if self.two_phase_dt not in ("auto", "pair", "acoustic"):
            raise ConfigError(f"Model.two_phase_dt must be 'auto', 'pair' or 'acoustic', got {self.two_phase_dt!r}")
        if not (0.0 <= self.lambda_splash <= 1.0):  # lambda <= 1 (1.001 with round-off): above 1, all is splash
            raise ConfigError(f"Model.lambda_splash must be in [0, 1] (a threshold on lambda, which is at most 1), "
                              f"got {self.lambda_splash!r}")
        b = self.rho_ratio_bounds
        if not (isinstance(b, (tuple, list)) and len(b) == 2 and all(_is_real(v) and math.isfinite(v) for v in b)):
            raise ConfigError(f"Model.rho_ratio_bounds must be two numbers (lo, hi), e.g. 0.8,1.25, got {b!r}")
        lo, hi = b
        if not (0.0 < lo < 1.0 < hi):
            raise ConfigError(f"Model.rho_ratio_bounds must satisfy 0 < lo < 1 < hi, got {self.rho_ratio_bounds!r}")
        if not (0.0 <= self.lambda_surface <= self.lambda_candidate <= 1.5):
            raise ConfigError("Model.lambda_surface <= Model.lambda_candidate required")

    def _check_types(self):
        """Every float field (and `float | None` one, unless None) a finite real number of any type (stored as a
        float), every bool field a bool: NaN, infinity, strings and bools-for-numbers are a ConfigError naming the
        field.  The field types are the annotations' text (``from __future__ import annotations``)."""
        for f in dataclasses.fields(self):
            val = getattr(self, f.name)
            if f.type in ("float", "float | None"):
                if val is None and f.type == "float | None":
                    continue
                if not (_is_real(val) and math.isfinite(val)):
                    raise ConfigError(f"Model.{f.name} must be a finite number, got {val!r}")
                object.__setattr__(self, f.name, float(val))
            elif f.type == "bool" and not isinstance(val, bool):
                raise ConfigError(f"Model.{f.name} must be True or False, got {val!r}")
        if isinstance(self.rho_ratio_bounds, list):
            object.__setattr__(self, "rho_ratio_bounds", tuple(self.rho_ratio_bounds))

    # ------------------------------------------------------------------ helpers
    def replace(self, **changes) -> Model:
        """A copy with some fields changed (validated)."""
        Model.check_changes(changes, "Model.replace")
        return dataclasses.replace(self, **changes)

    @staticmethod
    def field_names():
        return [f.name for f in dataclasses.fields(Model)]

    @staticmethod
    def check_changes(changes, what):
        """ConfigError naming `what` unless `changes` is a dict whose keys are all Model fields (with the nearest
        field's name for a misspelt one)."""
        if not isinstance(changes, dict):
            raise ConfigError(f"{what} must be a dict of warp_sph.Model fields, got {type(changes).__name__}")
        names = Model.field_names()
        bad = sorted(set(changes) - set(names))
        if bad:
            near = {k: difflib.get_close_matches(k, names, n=1) for k in bad}
            hint = "".join(f" ({k!r}: did you mean {m[0]!r}?)" for k, m in near.items() if m)
            raise ConfigError(f"{what}: unknown key(s) {bad}{hint} (unknown Model field(s); the fields are: "
                              f"{', '.join(names)})")

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["rho_ratio_bounds"] = list(self.rho_ratio_bounds)
        d["phases"] = [dataclasses.asdict(ph) for ph in self.phases]
        return d

    @staticmethod
    def from_dict(d: dict) -> Model:
        d = dict(d)
        if "rho_ratio_bounds" in d:
            d["rho_ratio_bounds"] = tuple(d["rho_ratio_bounds"])
        if "phases" in d:
            d["phases"] = tuple(Phase(**ph) for ph in d["phases"])
        gone = {k: d[k] for k, kept in REMOVED_FIELDS.items() if k in d and d[k] != kept}
        if gone:
            raise ConfigError(f"the stored model sets {gone}: option(s) removed from warp_sph.Model, which keeps "
                              f"{ {k: REMOVED_FIELDS[k] for k in gone} } (docs/model.md#removed); run it with the "
                              "version that wrote it")
        for k, ran in ADDED_FIELDS.items():
            d.setdefault(k, ran)
        known = set(Model.field_names())
        return Model(**{k: v for k, v in d.items() if k in known})

    @property
    def n_phases(self) -> int:
        return 1 + len(self.phases)

    def sgs_constant(self) -> float:
        """The constant C of mu^T = rho0 (C l)^2 D_sgs for the chosen subgrid model (0: no mu^T term)."""
        return float(self.C_sigma if self.sgs_model == "sigma" else self.C_S)

    def phase_constants(self):
        """[(rho0, c0, gamma, mu)] per phase id, c0 defaults resolved (phase 0's c0 must be set)."""
        out = [(self.rho0, self.c0, self.gamma, self.mu)]
        for ph in self.phases:
            c0 = ph.c0 if ph.c0 is not None else (C0_AIR_FACTOR * self.c0 if self.c0 is not None else None)
            out.append((ph.rho0, c0, ph.gamma, ph.mu))
        return out

    def smoothing_length(self, dim: int, dx: float) -> float:
        f = self.h_factor if self.h_factor is not None else H_FACTOR_DEFAULT
        return f * dx


def model_settings(items) -> dict:
    """Model overrides from ``name=value`` strings (the scripts' repeatable --set), each parsed by coerce_model_value."""
    out = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise ConfigError(f"--set expects name=value, got {item!r}")
        out[name.strip()] = coerce_model_value(name.strip(), text)
    return out


def coerce_model_value(name: str, text: str):
    """Parse a ``--set name=value`` string into the type of Model field ``name``."""
    fields = {f.name: f for f in dataclasses.fields(Model)}
    if name not in fields:
        raise ConfigError(f"unknown Model parameter {name!r}")
    default = getattr(Model(), name)
    t = text.strip()
    if fields[name].type == "float | str":  # a number or a named rule ("auto")
        try:
            return float(t)
        except ValueError:
            return t
    if isinstance(default, str):
        return t  # a choice such as shifting=none or density_diffusion=none: the string itself
    if t.lower() in ("none", "null"):
        return None
    if isinstance(default, bool):
        if t.lower() in ("1", "true", "yes", "on"):
            return True
        if t.lower() in ("0", "false", "no", "off"):
            return False
        raise ConfigError(f"--set {name}: expected a boolean, got {text!r}")
    if name == "phases":
        raise ConfigError("--set phases: further phases are set by the scene (e.g. phases=2 as a scene parameter)")
    if isinstance(default, tuple):
        try:
            return tuple(float(s) for s in t.strip("()[]").split(","))
        except ValueError:
            raise ConfigError(f"--set {name}: expected numbers separated by commas, got {text!r}") from None
    try:
        return float(t)
    except ValueError:
        raise ConfigError(f"--set {name}: expected a number, got {text!r}") from None
