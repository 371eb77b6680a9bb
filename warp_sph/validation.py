"""Validation cases (docs/validation.md#cases): each runs a scene, compares with an analytic solution or published data
and returns {"case", "passed", "metrics", "tolerances", "checks"}.  Used by `warp-sph validate`, the tests and the
benchmarks.  A layer above the scenes: the cases load them by name from the registry (warp_sph.scenes), and nothing
of the core imports this module (the CLI does, when asked to validate).

`quick=True` runs a smaller / shorter version that fits the CPU CI budget; the full version is what the acceptance
criteria name (run it on the GPU, or with --runslow on the CPU).
"""
from __future__ import annotations

import math
import time

import numpy as np

import warp_sph as ws
from warp_sph import analysis, scenes
from warp_sph.reference import DAM_BREAK_KO, DAM_BREAK_MM_225, DAM_BREAK_MM_1125, ghia_centrelines, ghia_v_at_odds

CASES = ("hydrostatic", "taylor_green", "dam_break", "rotating_patch", "poiseuille", "rayleigh_taylor", "couette",
         "standing_wave", "lid_driven_cavity", "elliptic_drop")


class Check:
    def __init__(self):
        self.items = []

    def __call__(self, name, value, op, limit):
        ok = {"<": value < limit, "<=": value <= limit, ">": value > limit, ">=": value >= limit}[op]
        ok = bool(ok) and bool(np.isfinite(value))
        self.items.append({"check": name, "value": float(value), "op": op, "limit": float(limit), "ok": ok})
        return ok

    @property
    def passed(self):
        return all(c["ok"] for c in self.items)


def _result(case, chk, metrics, t0, sim=None):
    if sim is not None and getattr(sim, "blow_up", None):
        chk("ran to the end without blow-up", 0.0, ">", 0.5)
        metrics["blow_up"] = sim.blow_up
        metrics["t_reached"] = sim.time
    out = {"case": case, "passed": chk.passed, "checks": chk.items, "metrics": metrics,
           "wall_seconds": time.perf_counter() - t0}
    if sim is not None:
        out["steps"] = sim.step_count
        out["particles"] = sim.pset.n
        out["particle_steps_per_second"] = sim.n_fluid * sim.step_count / max(out["wall_seconds"], 1e-9)
        # the time-stepping loop alone (no scene build, kernel compilation happens here on a cold cache)
        out["run_wall_seconds"] = sim.wall_seconds
        out["fluid_particles"] = sim.n_fluid
    return out


def _run(scene, device, t_end, output_every):
    """Run to t_end; a blow-up is recorded on sim.blow_up (its first line) instead of raised."""
    sim = ws.Simulation(scene, device=device, quiet=True)
    sim.blow_up = None
    try:
        sim.run(t_end=t_end, output_every=output_every)
    except ws.SimulationBlowUp as e:
        sim.blow_up = " ".join(str(e).splitlines()[:2])
    return sim


# ------------------------------------------------------------------------- hydrostatic (docs/validation.md#hydrostatic)
def hydrostatic(device="cpu", quick=False, model=None, resolution=None, t_nondim=None):
    """Tank at rest: bottom pressure (mean over the last 10 time units), linear p(z), E_k, penetration, drift."""
    res = resolution or (20 if quick else 40)
    T = t_nondim or (20.0 if quick else 100.0)
    t0 = time.perf_counter()
    scene = scenes.load("hydrostatic_2d", resolution=res, model=model)
    H, g = scene.info["H"], scene.info["g"]
    tu = math.sqrt(H / g)
    sim = _run(scene, device, T * tu, 0.5 * tu)
    hist = sim.metrics_history
    ts = np.array([m["time"] / tu for m in hist])
    last = ts >= ts[-1] - 10.0  # (ts[-1] = T unless the run blew up)
    dx = sim.pset.dx
    pb = float(np.mean([m["bottom_pressure_ratio"] for m, l in zip(hist, last, strict=True) if l]))
    ek_after = float(max([m["kinetic_energy_ratio"] for m, t in zip(hist, ts, strict=True)
                          if t >= min(10.0, 0.5 * T)] or [np.nan]))
    r2 = float(min(m["pressure_fit_r2"] for m, l in zip(hist, last, strict=True) if l))
    drift = float(abs(hist[-1]["free_surface_height"] - hist[0]["free_surface_height"]) / dx)
    pen = int(max(m["wall_penetrations"] for m in hist))
    chk = Check()
    chk("bottom p/(rho g H) - 1 (mean of last 10 units)", abs(pb - 1.0), "<", 0.01)
    chk("p(z) linear fit R^2", r2, ">", 0.999)
    chk("E_k/(M g H) after the transient", ek_after, "<", 1.0e-4)
    chk("free-surface drift / dx", drift, "<", 0.5)
    chk("wall penetrations", pen, "<=", 0)
    metrics = {"resolution": res, "t_end_nondim": T, "bottom_pressure_ratio": pb, "ek_ratio_max": ek_after,
               "r2_min": r2, "surface_drift_dx": drift, "penetrations": pen,
               "clearance_dx": [round(m["min_wall_clearance_dx"], 3) for m in hist[::4]],
               "ek_series": [m["kinetic_energy_ratio"] for m in hist[::4]],
               "model": sim.model.density_diffusion}
    return _result("hydrostatic", chk, metrics, t0, sim)


# ----------------------------------------------------------------------- Taylor-Green (docs/validation.md#taylor-green)
def taylor_green(device="cpu", quick=False, model=None, resolution=None, t_end=1.0, les=False, Re=100.0):
    """max|u| decay against exp(-8 pi^2 t / Re) at t = 1.  les=False: classical delta, C_S = 0 (acceptance);
    les=True: the model defaults (LES delta-term; no mu^T since decision 020) with `model` on top, reported."""
    res = resolution or (64 if not quick else 48)
    over = {} if les else {"density_diffusion": "classical", "C_S": 0.0}
    over.update(model or {})
    t0 = time.perf_counter()
    scene = scenes.load("taylor_green_2d", resolution=res, model=over, Re=Re)
    sim = _run(scene, device, t_end, t_end / 4)
    last = sim.metrics_history[-1]
    lam_min = min(m["lambda_min"] for m in sim.metrics_history)
    chk = Check()
    if not les:
        chk("|max|u|/exact - 1| at t_end", abs(last["decay_error"]), "<", 0.02)
        chk("L1 velocity error / U", last["l1_velocity_error"], "<", 0.02)
    chk("lambda_min (regular distribution)", lam_min, ">", 0.9)
    metrics = {"resolution": res, "les": les, "Re": Re, "decay_error": last["decay_error"],
               "l1_velocity_error": last["l1_velocity_error"], "lambda_min": lam_min,
               "max_speed": last["max_speed"], "max_speed_exact": last["max_speed_exact"]}
    return _result("taylor_green" + ("_les" if les else ""), chk, metrics, t0, sim)


# ----------------------------------------------------------------------------- dam break (docs/validation.md#dam-break)
def dam_break(device="cpu", quick=False, model=None, resolution=None):
    """Front Z(T) against the experiments (Martin & Moyce a = 1.125 in and 2.25 in, Koshizuka & Oka) for T <= 3.

    The three data sets differ by up to 0.5 a near T = 2.8 (gate opening, wall friction), more than the 0.3 a
    tolerance, so Z is compared with the band they span: its distance outside the band must stay below 0.3 for
    0.85 <= T <= 3 (where all three have data), and it must not lag the slowest experiment by more than one
    particle spacing (dx/a), the resolution of the front measurement."""
    res = resolution or (20 if quick else 40)
    t0 = time.perf_counter()
    scene = scenes.load("dam_break_2d", resolution=res, model=model)
    ts = scene.info["T_scale"]
    sim = _run(scene, device, 3.0 / ts, 0.1 / ts)
    T = np.array([m["T"] for m in sim.metrics_history])
    Z = np.array([m["Z"] for m in sim.metrics_history])
    grid = np.arange(0.85, 3.0 + 1e-9, 0.05)
    curves = np.array([np.interp(grid, d[:, 0], d[:, 1]) for d in (DAM_BREAK_MM_1125, DAM_BREAK_MM_225, DAM_BREAK_KO)])
    lo, hi = curves.min(axis=0), curves.max(axis=0)
    zs = np.interp(grid, T, Z)
    outside = np.maximum(np.maximum(lo - zs, zs - hi), 0.0)
    lag = float(np.max(lo - zs))
    # RMS of Z against Martin & Moyce's a = 2.25 in column (the scene's a) over the same T range
    rms_mm225 = float(np.sqrt(np.mean((zs - curves[1]) ** 2)))
    slack = sim.pset.dx / scene.info["a"]
    chk = Check()
    chk("max distance of Z outside the experimental band (0.85 <= T <= 3)", float(outside.max()), "<", 0.3)
    chk("max lag behind the slowest experiment (dx/a allowed)", lag, "<", slack)
    metrics = {"resolution": res, "T": T.tolist(), "Z": Z.tolist(), "max_outside_band": float(outside.max()),
               "max_lag": lag, "rms_vs_mm225": rms_mm225, "band_lo": lo.tolist(), "band_hi": hi.tolist(), "T_band": grid.tolist()}
    return _result("dam_break", chk, metrics, t0, sim)


# ------------------------------------------------------------------- rotating patch (docs/validation.md#rotating-patch)
def rotating_patch(device="cpu", quick=False, model=None, resolution=None, t_end=6.0, plain=False):
    """Tensile instability: with switch + PST no voids/clumps to t omega = 6 and L_z kept; `plain=True` runs the
    p_i + p_j form without PST, which the same checks must catch."""
    res = resolution or (30 if quick else 50)
    if quick and t_end == 6.0:
        t_end = 2.0  # CI budget; at 30^2 both outcomes (core clumps and voids / none) show by t omega = 2
    over = {"tensile_switch": False, "shifting": "none"} if plain else {}
    over.update(model or {})
    t0 = time.perf_counter()
    scene = scenes.load("rotating_patch_2d", resolution=res, model=over)
    sim = ws.Simulation(scene, device=device, quiet=True)
    blew = None
    try:
        sim.run(t_end=t_end, output_every=t_end / 12)
    except ws.SimulationBlowUp as e:
        blew = str(e).splitlines()[0]
    hist = sim.metrics_history
    fin = lambda k: [m[k] for m in hist if np.isfinite(m[k])] or [float("nan")]  # noqa: E731
    nn_int = min(fin("interior_min_nn_distance"))
    lam_int = min(fin("interior_lambda_min"))
    surf = max(m["surface_particle_ratio"] for m in hist)
    core_surf = max(m["core_surface_fraction"] for m in hist)
    lz = hist[-1]["Lz_ratio"]
    chk = Check()
    chk(f"reached t omega = {t_end:g} without blow-up", 0.0 if blew else 1.0, ">", 0.5)
    chk("interior min nearest-neighbour distance / dx (no clumps in the core)", nn_int, ">", 0.5)
    chk("interior lambda_min (no voids in the core)", lam_int, ">", 0.8)
    chk("L_z(t)/L_z(0)", lz, ">=", 0.98)
    metrics = {"resolution": res, "plain": plain, "t_reached": sim.time, "blow_up": blew,
               "interior_min_nn_distance": nn_int, "interior_lambda_min": lam_int,
               "min_nn_distance_all": min(m["min_nn_distance"] for m in hist),  # incl. the arms' tip fragments
               "surface_ratio_max": surf, "core_surface_fraction_max": core_surf, "Lz_ratio": lz}
    out = _result("rotating_patch" + ("_plain" if plain else ""), chk, metrics, t0, sim)
    if plain:  # the weak variant must be caught: the case passes when its checks fail
        out["expected_to_fail"] = True
        out["passed"] = not chk.passed
    return out


# --------------------------------------------------------------- Poiseuille and Couette (docs/validation.md#poiseuille)
def _plate_flow(case, scene_name, error_key, scale_name, device, quick, model, resolution, t_end):
    """A start-up flow between plates against its series solution: the largest error over the run (transient) and
    the centreline velocity at the end (steady, ~10 decay times of the slowest mode after L^2 / nu)."""
    res = resolution or (20 if quick else 40)
    t0 = time.perf_counter()
    scene = scenes.load(scene_name, resolution=res, model=model)
    L, nu = scene.info["L"], scene.info["nu"]
    tend = t_end or 1.0 * L * L / nu
    sim = _run(scene, device, tend, tend / 20)
    hist = sim.metrics_history[1:]
    trans = max(m[error_key] for m in hist)
    last = hist[-1]
    steady = abs(last["centreline_velocity"] / last["centreline_exact"] - 1.0)
    chk = Check()
    chk("steady centreline |u/u_exact - 1|", steady, "<", 0.01)
    chk(f"transient max |u - u_exact| / {scale_name}", trans, "<", 0.02)
    metrics = {"resolution": res, "steady_centreline_error": steady, "transient_max_error": trans}
    return _result(case, chk, metrics, t0, sim)


def poiseuille(device="cpu", quick=False, model=None, resolution=None, t_end=None):
    """Transient and steady plane Poiseuille flow against the Morris 1997 series solution."""
    return _plate_flow("poiseuille", "poiseuille_2d", "max_error_over_umax", "u_max", device, quick, model, resolution,
                       t_end)


def couette(device="cpu", quick=False, model=None, resolution=None, t_end=None):
    """Couette start-up against the series solution (Morris 1997): a moving wall (add_wall_box velocity)."""
    return _plate_flow("couette", "couette_2d", "max_error_over_U", "U", device, quick, model, resolution, t_end)


# ---------------------------------------------------------------------------------------------- standing wave
def zero_crossings(t, s):
    """Times where the series s(t) changes sign, by linear interpolation."""
    t, s = np.asarray(t, float), np.asarray(s, float)
    i = np.nonzero(np.signbit(s[:-1]) != np.signbit(s[1:]))[0]
    return t[i] + (t[i + 1] - t[i]) * s[i] / (s[i] - s[i + 1])


def standing_wave(device="cpu", quick=False, model=None, resolution=None, periods=2.5, **params):
    """Standing wave from rest (mode 1 unless params say otherwise): period from the zero crossings of the mode
    amplitude against linear theory (2 pi / sqrt(g k tanh kH)), and the amplitude kept over the run (free-surface
    dynamics, no spurious damping)."""
    res = resolution or (20 if quick else 40)
    t0 = time.perf_counter()
    scene = scenes.load("standing_wave_2d", resolution=res, model=model, **params)
    T, a = scene.info["period_theory"], scene.info["a"]
    sim = _run(scene, device, periods * T, T / 40)
    hist = sim.metrics_history
    t = np.array([m["time"] for m in hist])
    amp = np.array([m["mode_amplitude"] for m in hist])
    zc = zero_crossings(t, amp)
    period = float(2.0 * np.mean(np.diff(zc))) if len(zc) >= 2 else float("nan")
    # crest amplitude of the last half period against the first
    first = float(np.max(np.abs(amp[t <= 0.5 * T])))
    last = float(np.max(np.abs(amp[t >= t[-1] - 0.5 * T])))
    chk = Check()
    chk("|T_SPH / T_linear - 1|", abs(period / T - 1.0), "<", 0.03)
    chk("amplitude kept: last crest / first crest", last / first if first > 0 else float("nan"), ">", 0.8)
    chk("mean level drift / a", abs(hist[-1]["mean_level"] - hist[0]["mean_level"]) / a, "<", 0.2)
    metrics = {"resolution": res, "period": period, "period_theory": T, "zero_crossings": zc.tolist(),
               "first_crest": first, "last_crest": last, "amplitude_series": amp.tolist()}
    return _result("standing_wave", chk, metrics, t0, sim)


# ---------------------------------------------------------------------------------------------- elliptic drop
def elliptic_drop(device="cpu", quick=False, model=None, resolution=None, t_end=0.0076):
    """Monaghan's elliptic drop to A0 t = 0.76: the semi-axes against the ODE of the inviscid incompressible drop
    (largest relative error over the run), the area a b / R^2 (compressibility) and the kinetic energy against the
    exact (rho/2) A^2 (a^2 + b^2)/4 per unit mass (the dissipation of the delta term and the Smagorinsky viscosity,
    which does not vanish in this pure strain: 3.3% at R/20, 1.1% at R/40, 1.0% at R/20 with C_S = 0, measured)."""
    res = resolution or (20 if quick else 40)
    t0 = time.perf_counter()
    scene = scenes.load("elliptic_drop_2d", resolution=res, model=model)
    sim = _run(scene, device, t_end, t_end / 19)
    hist = sim.metrics_history
    b_err = max(abs(m["b_error"]) for m in hist)
    a_err = max(abs(m["a_error"]) for m in hist)
    area = max(abs(m["area_ratio"] - 1.0) for m in hist)
    ek = min(m["kinetic_energy_ratio"] for m in hist)
    chk = Check()
    chk("max |b_SPH / b_exact - 1| (semi-major axis)", b_err, "<", 0.01)
    chk("max |a_SPH / a_exact - 1| (semi-minor axis)", a_err, "<", 0.01)
    chk("max |a b / R^2 - 1| (area kept)", area, "<", 0.01)
    chk("min E_k / E_k,exact (energy kept)", ek, ">", 0.95 if quick else 0.98)
    metrics = {"resolution": res, "A0_t_end": hist[-1]["A0_t"], "b_end": hist[-1]["b"],
               "b_exact_end": hist[-1]["b_exact"], "max_b_error": b_err, "max_a_error": a_err,
               "max_area_error": area, "min_kinetic_energy_ratio": ek,
               "b_series": [m["b"] for m in hist], "b_exact_series": [m["b_exact"] for m in hist]}
    return _result("elliptic_drop", chk, metrics, t0, sim)


# ---------------------------------------------------------------------------------------------- lid-driven cavity
# (Re, quick): (t_end U/L, u limit, v limit), measured (docs/validation.md#lid-driven-cavity; C_S = 0 at Re 400 and
# 1000, docs/decisions/018-cavity-without-smagorinsky.md):
# Re = 100, L/30: 0.062 / 0.018, L/60: 0.036 / 0.012; Re = 400, L/30: 0.077 / 0.079, L/60: 0.045 / 0.025;
# Re = 1000, L/30: 0.106 / 0.131 (under-resolved), L/60: 0.069 / 0.054.  A lid that does not drive the flow misses
# by 0.84 U.  Those with the shifting's M3 term on; M3 off (docs/decisions/019-m3-off-with-m2.md): Re = 100, L/30:
# 0.049 / 0.014; Re = 400, L/30: v 0.114 (its limit raised from 0.10 to 0.14, the same margin), L/60: 0.042 / 0.036
_CAVITY_RUNS = {(100.0, True): (12.0, 0.08, 0.04), (100.0, False): (20.0, 0.04, 0.02),
                (400.0, True): (20.0, 0.10, 0.14), (400.0, False): (24.0, 0.06, 0.05),
                (1000.0, True): (30.0, 0.15, 0.16), (1000.0, False): (30.0, 0.08, 0.07)}


def lid_driven_cavity(device="cpu", quick=False, model=None, resolution=None, t_end=None, u_tol=None, v_tol=None,
                      Re=100.0):
    """Lid-driven cavity against Ghia, Ghia & Shin 1982 at Re = 100 (the δ-LES-SPH defaults) or Re = 400 and 1000
    (C_S = 0 unless `model` says otherwise: at these resolutions the Smagorinsky term with l = 4 dx thickens the lid's
    boundary layer, docs/decisions/018-cavity-without-smagorinsky.md): the centreline profiles u(x = L/2, y) and
    v(x, y = L/2), probed by first-order MLS at Ghia's points and averaged over the second half of the run (the weakly
    compressible flow keeps an acoustic flicker of ~0.005 U), within u_tol and v_tol of U at every point (Re = 400:
    but the one Table II point at odds with its neighbours, reference.ghia_v_at_odds, whose error is reported)."""
    try:
        Re = float(Re)
    except (TypeError, ValueError):
        raise ws.ConfigError(f"lid_driven_cavity Re must be 100, 400 or 1000, got {Re!r}") from None
    if (Re, True) not in _CAVITY_RUNS:
        raise ws.ConfigError(f"lid_driven_cavity Re must be 100, 400 or 1000 (the cases with measured limits), "
                             f"got {Re!r}")
    res = resolution or (30 if quick else 60)
    tend_d, u_d, v_d = _CAVITY_RUNS[(Re, bool(quick))]
    tend, u_tol, v_tol = t_end or tend_d, u_tol or u_d, v_tol or v_d
    over = {**({} if Re == 100.0 else {"C_S": 0.0}), **(model or {})}
    t0 = time.perf_counter()
    scene = scenes.load("lid_driven_cavity_2d", resolution=res, model=over, Re=Re)
    U, L = scene.info["U"], scene.info["L"]
    pu, uref, pv, vref = ghia_centrelines(Re, L, U)
    odd = ghia_v_at_odds(Re)
    h = scene.smoothing_length()
    sim = ws.Simulation(scene, device=device, quiet=True)
    sim.blow_up = None
    us, vs, n_avg = [], [], 20
    try:
        sim.run(t_end=0.5 * tend, output_every=0.5 * tend / 10)
        for k in range(1, n_avg + 1):
            sim.run(t_end=0.5 * tend * (1.0 + k / n_avg))
            snap = sim.snapshot()
            f = snap["kind"] == ws.Kind.FLUID
            x = snap["x"][f][:, :2].astype(np.float64)
            us.append(analysis.mls_probe(x, snap["v"][f][:, 0], pu, h))
            vs.append(analysis.mls_probe(x, snap["v"][f][:, 1], pv, h))
    except ws.SimulationBlowUp as e:
        sim.blow_up = " ".join(str(e).splitlines()[:2])
    u = np.mean(us, axis=0) if us else np.full(len(uref), np.nan)
    v = np.mean(vs, axis=0) if vs else np.full(len(vref), np.nan)
    eu = np.abs(u - uref) / U
    ev = np.abs(v - vref) / U
    chk = Check()
    chk("max |u - u_Ghia| / U on x = L/2", float(np.max(eu)), "<", u_tol)
    chk("max |v - v_Ghia| / U on y = L/2" + (" (but Ghia's point at odds)" if odd.any() else ""),
        float(np.max(ev[~odd])), "<", v_tol)
    metrics = {"resolution": res, "Re": Re, "t_end": tend, "C_S": sim.model.C_S,
               "u_max_error": float(np.max(eu)), "v_max_error": float(np.max(ev[~odd])),
               "u_mean_error": float(np.mean(eu)), "v_mean_error": float(np.mean(ev[~odd])),
               "v_error_at_odds_point": [float(e) for e in ev[odd]],
               "u_centreline": u.tolist(), "v_centreline": v.tolist(),
               "u_min": float(np.min(u) / U), "v_min": float(np.min(v) / U), "v_max": float(np.max(v) / U)}
    return _result("lid_driven_cavity" + ("" if Re == 100.0 else f"_re{Re:g}"), chk, metrics, t0, sim)


# ----------------------------------------------------------------- Rayleigh-Taylor (docs/validation.md#rayleigh-taylor)
def rayleigh_taylor_linear_scene(resolution=100, model=None, a0=0.005, conform=True, walls="periodic",
                                 pressure_datum="interface"):
    """The scene of the linear RT test (see rayleigh_taylor_linear)."""
    return scenes.load("rayleigh_taylor_2d", resolution=resolution, model=model, a0=a0, mode="cos",
                          seed_velocity=True, conform=conform, walls=walls, pressure_datum=pressure_datum)


def rayleigh_taylor_linear(device="cpu", resolution=100, a0=0.005, t_end=0.9, model=None, conform=True,
                           walls="periodic", pressure_datum="interface"):
    """Linear RT growth (docs/validation.md#rayleigh-taylor): single mode cos(kx), seeded with the eigenmode
    velocity; the growth rate fitted to ln|vertical-momentum mode| against the equal-nu viscous theory.
    conform: the lattice displaced by the eigenmode (no staircase interface); walls: "periodic" sides are the
    unbounded problem the theory solves ("free-slip" side walls its mirror image; no-slip walls brake the mode where
    its vertical velocity is largest: sigma/theory 0.56 against 0.72 at L/40); pressure_datum "interface": gauge
    p = 0 at the undisturbed interface (the level is free in the closed box, but the SPH pressure sum's zeroth-order
    error gives the lattice a shear stiffness ~ p that holds the mode back: 0.74 with p = 0 at the top wall, L/40)."""
    t0 = time.perf_counter()
    scene = rayleigh_taylor_linear_scene(resolution, model, a0, conform, walls, pressure_datum)
    sim = _run(scene, device, t_end, t_end / 18)
    hist = sim.metrics_history
    t = np.array([m["time"] for m in hist])
    a = np.abs(np.array([m["vy_mode"] for m in hist]))
    use = t >= 0.1 * t_end
    sigma = float(np.polyfit(t[use], np.log(a[use]), 1)[0]) if np.count_nonzero(use) > 2 else float("nan")
    theory = scene.info["sigma_theory"]
    chk = Check()
    chk("|sigma_SPH / sigma_theory - 1|", abs(sigma / theory - 1.0), "<", 0.10)
    metrics = {"resolution": resolution, "walls": walls, "pressure_datum": pressure_datum, "sigma": sigma,
               "sigma_theory": theory, "sigma_inviscid": scene.info["sigma_inviscid"], "amplitude_series": a.tolist()}
    return _result("rayleigh_taylor_linear", chk, metrics, t0, sim)


def run_cases(cases=None, device="cpu", quick=False):
    """Run the named cases (all by default) and return their results."""
    cases = list(cases or CASES)
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        raise ws.ConfigError(f"unknown validation case(s) {unknown}; available: {list(CASES)}")
    out = []
    for c in cases:
        if c == "taylor_green":
            out.append(taylor_green(device, quick))
            if not quick:
                out.append(taylor_green(device, quick, resolution=128))
                out.append(taylor_green(device, quick, les=True))
        elif c == "rotating_patch":
            out.append(rotating_patch(device, quick))
            out.append(rotating_patch(device, quick, plain=True))
        elif c == "hydrostatic":
            out.append(hydrostatic(device, quick))
            if not quick:
                out.append(hydrostatic(device, quick, model={"density_diffusion": "classical"}))
        elif c == "lid_driven_cavity":
            out.append(lid_driven_cavity(device, quick))
            if not quick:
                out.append(lid_driven_cavity(device, quick, Re=400.0))
                out.append(lid_driven_cavity(device, quick, Re=1000.0))
        elif c == "rayleigh_taylor":  # the linear growth (two-phase)
            out.append(rayleigh_taylor_linear(device, resolution=40 if quick else 100))
        else:
            out.append(globals()[c](device, quick))
    return out
