"""Multiphase building blocks (issue 4): per-phase EOS and initial state, phase bookkeeping, input errors.
The physics acceptance (two-layer tank, Rayleigh-Taylor, bubble) is not claimed yet."""
import numpy as np
import pytest

import warp_sph as ws


def _two_layer(res=10):
    return ws.scenes.load("two_layer_hydrostatic_2d", resolution=res)


def test_initial_density_and_mass_per_phase():
    scene = _two_layer()
    ps = scene.build()
    m = ps.model
    consts = m.phase_constants()
    assert consts[1][1] == pytest.approx(4.3 * m.c0)  # spec §5.2 default c0 of air
    g, H, Ha = scene.info["g"], scene.info["H"], scene.info["air_depth"]
    f = ps.kind == 0
    for c in (0, 1):
        sel = f & (ps.phase == c)
        rho0, c0, gam, _ = consts[c]
        y = ps.x[sel, 1].astype(np.float64)
        p = np.where(c == 0, 1.2 * g * Ha + rho0 * g * (H - y), rho0 * g * (H + Ha - y))
        rho = rho0 * (1.0 + gam * p / (rho0 * c0**2)) ** (1.0 / gam)  # inverse Tait, spec §5.1
        assert np.allclose(ps.rhop[sel], rho - rho0, rtol=1e-4, atol=1e-6 * rho0)
        assert np.allclose(ps.mass[sel], rho * ps.dx**2, rtol=1e-5)


def test_per_phase_eos_on_the_device():
    scene = _two_layer()
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    snap = sim.snapshot()  # pressure from the device EOS of each particle's phase
    f = snap["kind"] == 0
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
    # a smoke test of the compiled multiphase passes (the settling itself is issue 4's open acceptance item)
    scene = _two_layer()
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    s0 = sim.snapshot()
    sim.advance(30)
    s1 = sim.snapshot()
    assert np.array_equal(s0["phase"], s1["phase"])
    assert np.all(np.isfinite(s1["v"])) and np.all(np.isfinite(s1["p"]))
