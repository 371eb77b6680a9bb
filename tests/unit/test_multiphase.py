"""Multiphase building blocks: per-phase EOS and initial state, phase bookkeeping, input errors.
The physics acceptance (two-layer tank, Rayleigh-Taylor, bubble) is not claimed yet."""
import numpy as np
import pytest

import warp_sph as ws
from warp_sph import Kind, scenes


def _two_layer(res=10, **model):
    return scenes.load("two_layer_hydrostatic_2d", resolution=res, model=model)


def test_initial_density_and_mass_per_phase():
    scene = _two_layer()
    ps = scene.build()
    m = ps.model
    consts = m.phase_constants()
    assert consts[1][1] == pytest.approx(4.3 * m.c0)  # default c0 of air (docs/model.md#sound-speed)
    g, H, Ha = scene.info["g"], scene.info["H"], scene.info["air_depth"]
    f = ps.kind == Kind.FLUID
    for c in (0, 1):
        sel = f & (ps.phase == c)
        rho0, c0, gam, _ = consts[c]
        y = ps.x[sel, 1].astype(np.float64)
        p = np.where(c == 0, 1.2 * g * Ha + rho0 * g * (H - y), rho0 * g * (H + Ha - y))
        rho = rho0 * (1.0 + gam * p / (rho0 * c0**2)) ** (1.0 / gam)  # inverse Tait, docs/model.md#eos
        assert np.allclose(ps.rhop[sel], rho - rho0, rtol=1e-4, atol=1e-6 * rho0)
        assert np.allclose(ps.mass[sel], rho * ps.dx**2, rtol=1e-5)


def test_per_phase_eos_on_the_device():
    scene = _two_layer()
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    snap = sim.snapshot()  # pressure from the device EOS of each particle's phase
    f = snap["kind"] == Kind.FLUID
    g, H, Ha = scene.info["g"], scene.info["H"], scene.info["air_depth"]
    y = snap["x"][f, 1]
    ph = snap["phase"][f]
    p_exact = np.where(ph == 0, 1.2 * g * Ha + 1000.0 * g * (H - y), 1.2 * g * (H + Ha - y))
    err = np.abs(snap["p"][f] - p_exact)
    assert err[ph == 0].max() < 1e-3 * 1000.0 * g * H
    assert err[ph == 1].max() < 2e-2 * 1.2 * g * Ha  # air: float32 rho' of a 1.2 kg/m^3 phase
    assert np.allclose(snap["rho"][f][ph == 1], 1.2, rtol=1e-3)


def test_phase_out_of_range_is_a_config_error():
    sc = ws.Scene(dim=2, dx=0.1, model=ws.Model(c0=10.0))
    with pytest.raises(ws.ConfigError, match="phase"):
        sc.add_fluid_box((0, 0), (1, 1), phase=1)
    with pytest.raises(ws.ConfigError, match="Phase.rho0"):
        ws.Phase(rho0=-1.0)
    with pytest.raises(ws.ConfigError, match="interface_pressure"):
        ws.Model(interface_pressure="magic")


def test_multiphase_kernels_run_and_keep_phase_ids():
    # a smoke test of the compiled multiphase passes (the settling itself is the two-layer tank's open acceptance item)
    scene = _two_layer()
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    s0 = sim.snapshot()
    sim.advance(30)
    s1 = sim.snapshot()
    assert np.array_equal(s0["phase"], s1["phase"])
    assert np.all(np.isfinite(s1["v"])) and np.all(np.isfinite(s1["p"]))


# ---------------------------------------------------------------- bubble rise
def test_air_components_counts_separate_regions():
    from warp_sph.scenes.bubble_rise_2d import air_components

    dx = 0.01
    g = np.stack(np.meshgrid(np.arange(10) * dx, np.arange(10) * dx), -1).reshape(-1, 2)
    assert air_components(g, 1.5 * dx) == (1, 100)
    two = np.concatenate([g, g + np.array([0.2, 0.0])])  # a second disk 10 dx beyond the first one's edge
    assert air_components(two, 1.5 * dx) == (2, 100)
    assert air_components(two, 0.2)[0] == 1  # within the link length they join


def _bubble_run(eps, t_nondim=1.5, res=6, **model):
    scene = scenes.load("bubble_rise_2d", resolution=res, model={"interface_epsilon": eps, **model})
    tu = scene.info["time_unit"]
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    hist = []
    for k in range(1, 4):
        sim.run(t_end=t_nondim * tu * k / 3)
        hist.append(scene.metrics(sim.snapshot()))
    return scene, sim, hist


@pytest.mark.slow
def test_bubble_stays_one_region_with_repulsion_and_not_without():
    # R_b/dx = 6 to t sqrt(g/R_b) = 1.5 (CPU ~10 min for both runs).  Measured (docs/validation.md#reported): eps 0.05:
    # one air component and no water inside the bubble at every output; eps 0: water particles inside the bubble
    # (10 at 1.5)
    scene, sim, hist = _bubble_run(0.05)
    assert all(m["air_components"] == 1 for m in hist)
    assert all(m["water_inside_bubble"] == 0 for m in hist)
    # the rise against potential flow (added mass of a cylinder = displaced mass, y_c - y_0 = a t^2/2): between half
    # of it and 1.1 times it (measured 0.62 at t sqrt(g/R_b) = 1.5, 0.82 at 0.5: the bubble deforms and slows)
    a = scene.info["initial_acceleration_theory"]
    t = sim.time
    rise = hist[-1]["centroid_y"] - scene.info["centre"][1]
    assert 0.5 * 0.5 * a * t * t < rise < 1.1 * 0.5 * a * t * t
    _, _, weak = _bubble_run(0.0, interface_pressure="switch")
    assert max(m["water_inside_bubble"] for m in weak) >= 5  # the paper's sum without eq. (6) inter-penetrates


# ---------------------------------------------------------------- two-layer tank
def _two_layer_history(res=20, t_nondim=10.0, n_out=5):
    scene = _two_layer(res, interface_pressure="switch")  # the seed's sum over both phases
    tu = scene.info["time_unit"]
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    hist = []
    for k in range(1, n_out + 1):
        sim.run(t_end=t_nondim * tu * k / n_out)
        hist.append(scene.metrics(sim.snapshot()))
    return hist


@pytest.fixture(scope="module")
def two_layer_history():
    return _two_layer_history()


@pytest.mark.slow
def test_two_layer_interface_stays_flat_and_unmixed(two_layer_history):
    # H/dx = 20 to t sqrt(g/H) = 10 (CPU ~6 min: the interface time step, resolve.acoustic_speed).  Measured with the
    # seed's pair (docs/decisions/014-cross-phase-pair-form.md): flatness <= 0.15 dx, no
    # particle on the wrong side; with the density-weighted pair the interface grew to 4 dx by t sqrt(g/H) = 1.4
    assert all(m["interface_flatness_dx"] < 0.5 for m in two_layer_history)
    assert all(m["mixed_particles"] == 0 for m in two_layer_history)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the two-layer tank at rest not met at H/dx = 20: max |u| ~1e-2 sqrt(gH) (the "
                   "single-phase tank has 5e-3 at this resolution) and an O(dx) interface pressure jump of ~3% "
                   "rho_w g H (the air settles at the top water row's pressure, rho_w g dx/2 above the exact value)")
def test_two_layer_settles_with_continuous_pressure(two_layer_history):
    last = two_layer_history[-1]
    assert max(last["max_speed_water"], last["max_speed_air"]) < 1e-3
    assert last["interface_pressure_jump"] < 0.01


def test_acoustic_speed_of_the_interface_pair():
    from warp_sph.resolve import acoustic_speed

    one = ws.Model(c0=40.0)
    assert acoustic_speed(one) == pytest.approx(40.0)  # single phase: unchanged
    air = (ws.Phase(rho0=1.2, gamma=1.4),)
    m = ws.Model(c0=40.0, phases=air, interface_pressure="switch")  # the seed's sum: c_w sqrt(rho_w / rho_a)
    assert acoustic_speed(m) == pytest.approx(40.0 * (1000.0 / 1.2) ** 0.5)
    w = m.replace(interface_pressure="weighted")  # the light phase feels its own pressure: fastest phase
    assert acoustic_speed(w) == pytest.approx(4.3 * 40.0)


# ---------------------------------------------------------------- the two-phase step (docs/multiphase-step.md)
def test_two_phase_step_rules():
    from warp_sph.resolve import acoustic_speed, two_phase_step
    from warp_sph.solver import pass_config, switch_further_phases

    air = (ws.Phase(rho0=1.2, gamma=1.4),)
    imp = ws.Model(c0=40.0, phases=air)  # the default: the impedance interface (decision 021)
    m = imp.replace(interface_pressure="switch")
    assert two_phase_step(m) == "pair" and two_phase_step(imp) == "acoustic"
    assert acoustic_speed(imp) == pytest.approx(4.3 * 40.0)  # the fastest phase: the air, as the seed's step
    assert acoustic_speed(imp.replace(two_phase_dt="pair")) == pytest.approx(40.0 * (1000.0 / 1.2) ** 0.5)
    assert acoustic_speed(m.replace(two_phase_dt="acoustic")) == pytest.approx(4.3 * 40.0)
    assert switch_further_phases(m) and not switch_further_phases(imp)
    assert switch_further_phases(imp.replace(tensile_switch_phases="all"))
    with pytest.raises(ws.ConfigError, match="two_phase_dt"):
        ws.Model(two_phase_dt="fast")
    with pytest.raises(ws.ConfigError, match="tensile_switch_phases"):
        ws.Model(tensile_switch_phases="air")
    # the option compiles in only where it is selected (wp.static in kernels/rhs.py)
    cfg = pass_config(_two_layer().build())
    assert cfg.interface_pressure_impedance and not cfg.switch_further_phases
    assert not pass_config(_two_layer(interface_pressure="switch").build()).interface_pressure_impedance
    single = scenes.load("hydrostatic_2d", resolution=10, model={"interface_pressure": "impedance"})
    assert not pass_config(single.build()).multiphase  # one phase: no multiphase code at all


def test_impedance_weights_are_adjoint_and_consistent():
    # C1 weights A_ij = 2 z_j/(z_i + z_j) sum to 2 (zeroth-order consistency of the pair sum for p_i = p_j) and the
    # pair pressure is A_ij p_i + A_ji p_j = 2 p* (energy-consistent with the weighted C1); equal impedances: the
    # single-phase sum
    zw, za = 1000.0 * 50.0, 1.2 * 215.0
    A_wa, A_aw = 2 * za / (zw + za), 2 * zw / (zw + za)
    assert A_wa + A_aw == pytest.approx(2.0)
    assert A_wa < 0.011  # water barely sees the air's velocity: the c_w sqrt(rho_w/rho_a) pair mode is gone
    pw, pa = 300.0, 5.0
    assert 2 * (za * pw + zw * pa) / (zw + za) == pytest.approx(A_wa * pw + A_aw * pa)


def _air_outside_the_tank(scene, snap):
    """Air particles past the tank's inner faces (in a wall layer or beyond)."""
    f = (snap["kind"] == Kind.FLUID) & (snap["phase"] == 1)
    x = snap["x"][f]
    W, top = scene.info["width"], scene.info["H"] + scene.info["air_depth"]
    return int(np.count_nonzero((x[:, 0] < 0) | (x[:, 0] > W) | (x[:, 1] < 0) | (x[:, 1] > top)))


def _impedance_tank(res, t_nondim, n_out, **scene_args):
    """The two-layer tank with the defaults (the impedance interface, its background pressure, no lid pressure)."""
    scene = scenes.load("two_layer_hydrostatic_2d", resolution=res, **scene_args)
    tu = scene.info["time_unit"]
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    hist = []
    for k in range(1, n_out + 1):
        sim.run(t_end=t_nondim * tu * k / n_out)
        snap = sim.snapshot()
        hist.append(dict(scene.metrics(snap), air_outside=_air_outside_the_tank(scene, snap)))
    return scene, sim, hist


def test_impedance_tank_at_the_acoustic_step_keeps_the_hydrostatic_jump():
    # docs/multiphase-step.md: H/dx = 20 (~530 steps, ~15 s), the defaults (no lid), to t sqrt(g/H) = 1 at the acoustic
    # step of the air (the pair rule would take 6.7x the steps): the pressure each side of the interface meets
    # (jump < 1% of rho_w g H, the analytic hydrostatic value 0), the bottom pressure is rho_w g H within 3%, and
    # no particle crosses the interface
    scene, sim, hist = _impedance_tank(20, 1.0, 1)
    from warp_sph.resolve import acoustic_speed

    m = scene.model
    dt_ac = m.cfl_acoustic * float(sim.solver.prm.h) / acoustic_speed(m)
    assert sim.step_count <= 1.05 * sim.time / dt_ac + 2
    assert acoustic_speed(m) == pytest.approx(max(c[1] for c in m.phase_constants()))
    for h in hist:
        assert h["interface_pressure_jump"] < 0.01
        assert abs(h["bottom_pressure_ratio"] - 1.0) < 0.03
        assert h["mixed_particles"] == 0
        assert h["interface_flatness_dx"] < 0.5
        assert h["air_outside"] == 0


@pytest.mark.slow
def test_impedance_tank_to_t10_settles():
    # H/dx = 20 to t sqrt(g/H) = 10 (CPU ~2.5 min, ~5,270 steps), the defaults, no lid pressure: without the
    # background pressure air went through the side walls from t ~ 7 (docs/multiphase-step.md#background)
    scene, sim, hist = _impedance_tank(20, 10.0, 5)
    for h in hist:
        assert h["interface_pressure_jump"] < 0.01
        assert h["mixed_particles"] == 0
        assert h["air_outside"] == 0
    last = hist[-1]
    assert last["max_speed_water"] < 1e-2 and last["max_speed_air"] < 1e-2


def test_background_pressure_rule():
    from warp_sph.resolve import background_pressure

    enclosed = _two_layer(20).build()
    rho_w, g = 1000.0, 9.81
    x = enclosed.x[np.isin(enclosed.kind, (Kind.WALL_FREE_SLIP, Kind.WALL_NO_SLIP))]
    L = float(np.ptp(x[:, 1]))
    assert background_pressure(enclosed.model, enclosed) == pytest.approx(0.05 * rho_w * g * L)
    assert background_pressure(_two_layer(20, interface_pressure="switch").build().model, enclosed) == 0.0
    assert background_pressure(_two_layer(20, background_pressure=250.0).build().model, enclosed) == 250.0
    for name, args in (("hydrostatic_2d", {}), ("slug_impact_2d", {"phases": 2})):  # one phase; a free surface
        ps = scenes.load(name, resolution=10, **args).build()
        assert background_pressure(ps.model, ps) == 0.0
    jet = scenes.load("davinci_jet", resolution=4, phases=2).build()  # open boundaries
    assert background_pressure(jet.model, jet) == 0.0
    rec = ws.Model(c0=40.0).to_dict()
    del rec["background_pressure"]  # a record written before the option: restarts as it ran
    assert ws.Model.from_dict(rec).background_pressure == 0.0
    for bad in (-1.0, float("nan"), "high", True):
        with pytest.raises(ws.ConfigError, match="background_pressure"):
            ws.Model(background_pressure=bad)


def test_light_phase_blow_up_bound_is_phase_0s_pressure_bound():
    # a further phase's upper bound on rho/rho0: the density its own Tait EOS reaches at the pressure of phase 0's
    # bound (docs/decisions/021-impedance-interface-by-default.md): water 1.25 at c0 = 40 m/s is 8.6e5 Pa, which air
    # (rho0 1.2, gamma 1.4, c0 = 4.3 x 40) reaches at 12.7 x its rest density
    from warp_sph.resolve import upper_density_bounds

    m = ws.Model(c0=40.0, phases=(ws.Phase(rho0=1.2, gamma=1.4),))
    p_hi = 1000.0 * 40.0**2 / 7.0 * (1.25**7 - 1.0)
    ca = 4.3 * 40.0
    expected = (1.0 + p_hi * 1.4 / (1.2 * ca * ca)) ** (1.0 / 1.4)
    assert upper_density_bounds(m) == pytest.approx([1.25, expected])
    assert expected > 10.0
    same = ws.Model(c0=40.0, phases=(ws.Phase(rho0=1000.0, gamma=7.0, c0=40.0),))
    assert upper_density_bounds(same) == pytest.approx([1.25, 1.25])  # the same fluid: the same bound
