"""Scene taylor_green_3d (docs/validation.md#tgv3d) at a tiny size on the CPU: the initial state against the analytic
field (E_k(0) = 0.125 V0^2, eps(0) = 2 nu <zeta> = 0.75/Re), a few steps without blow-up with E_k decaying, no energy
gain in the laminar start with the defaults (and the gain of the M3 term alone), and the benchmark's peak finder on a known parabola.  The resolution study itself is GPU work (benchmarks/accuracy/tgv3d.py)."""
import importlib.util
import os

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import scenes

_path = os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks", "accuracy", "tgv3d.py")
_spec = importlib.util.spec_from_file_location("tgv3d_bench", _path)
tgv3d = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(tgv3d)


def _initial(n, device):
    scene = scenes.load("taylor_green_3d", resolution=n)
    return scene.metrics(ws.Simulation(scene, device=device, quiet=True).snapshot())


def test_initial_state_matches_the_analytic_field(device):
    m16, m24 = _initial(16, device), _initial(24, device)
    for m in (m16, m24):
        assert m["E_k"] == pytest.approx(tgv3d.EK0_REF, rel=1e-4)  # the lattice samples sin^2 cos^2 cos^2 exactly
    # 2 nu <zeta> from the SPH vorticity against nu <|omega|^2> = 0.75/Re, converging at second order: the kernel
    # smooths the k = 1 mode by ~(h k)^2 (measured on the CPU at h = 1.5 dx: -24.5% at 16^3, -11.7% at 24^3, -6.8%
    # at 32^3; at the default h = 2 dx: -39.3% / -19.8%, the (2/1.5)^2 = 1.78 times larger error)
    e16, e24 = (abs(m["eps_enstrophy"] / tgv3d.EPS0_REF - 1.0) for m in (m16, m24))
    assert e24 < 0.25 and e16 / e24 > 1.8, (e16, e24)


@pytest.mark.parametrize("les", ["on", "off"])
def test_a_few_steps(device, les):
    r = tgv3d.run_one(8, les, device, t_end=0.03, output_every=0.01)
    assert r["blow_up"] is None, r["blow_up"]
    e = np.array(r["E_k"])
    assert len(e) == 4 and np.all(np.diff(e) < 0), e  # kinetic energy decays
    assert np.all(np.array(r["eps"]) > 0)


def _energy_history(n, device, model, outputs=6, every=0.125):
    scene = scenes.load("taylor_green_3d", resolution=n, model=model)
    metrics, scene.metrics = scene.metrics, None
    sim = ws.Simulation(scene, device=device, quiet=True)
    e = [metrics(sim.snapshot(order="solver"))["E_k"]]
    for k in range(1, outputs + 1):
        sim.run(t_end=every * k)
        e.append(metrics(sim.snapshot(order="solver"))["E_k"])
    return np.array(e)


def test_m3_alone_gains_energy_and_the_default_does_not(device):
    """The laminar start of the 3D vortex (16^3, LES off, t <= 0.75) only loses energy in a physical flow.  With the
    shifting's M3 = -rho u div(du) on its own (without M2, its other half) E_k rises between outputs (measured on the
    CPU: 0.124720 -> 0.124917 from t = 0.25 to 0.5); with the defaults it decays at every output
    (docs/decisions/019-m3-off-with-m2.md)."""
    off = dict(tgv3d.LES["off"])
    gain = np.diff(_energy_history(16, device, dict(off, shifting_m3=True))).max()
    assert gain > 5e-5, gain  # the plain M3 term injects energy
    e = _energy_history(16, device, off)
    assert np.all(np.diff(e) < 0), e


def test_order_free_outputs_equal_the_snapshot_metrics(device):
    # run_one takes its outputs between runs from the device arrays without the id reorder; the same run through
    # Simulation.run with the scene's metrics on full snapshots must give the same series (sums in another order)
    r = tgv3d.run_one(8, "on", device, t_end=0.02, output_every=0.01)
    scene = scenes.load("taylor_green_3d", resolution=8, model=tgv3d.LES["on"])
    sim = ws.Simulation(scene, device=device, quiet=True).run(t_end=0.02, output_every=0.01)
    assert r["steps"] == sim.step_count
    for key in ("t", "E_k", "eps_enstrophy"):
        ref = np.array([m[key] for m in sim.metrics_history])
        np.testing.assert_allclose(r[key], ref, rtol=1e-9, err_msg=key)


def test_an_interrupted_run_keeps_its_outputs(device, monkeypatch):
    # a time limit (timeout -s INT) interrupts the 3rd run toward an output: the 3 outputs before it stay, incomplete
    calls = {"n": 0}
    run = ws.Simulation.run

    def run_then_interrupt(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return run(self, *a, **k)

    monkeypatch.setattr(ws.Simulation, "run", run_then_interrupt)
    r = tgv3d.run_one(8, "off", device, t_end=0.05, output_every=0.01)
    assert r["complete"] is False and r["blow_up"] is None
    assert np.allclose(r["t"], [0.0, 0.01, 0.02]) and len(r["E_k"]) == 3


def test_peak_finder():
    t = np.linspace(0.0, 20.0, 201)
    eps = 0.0128 - 1e-4 * (t - 8.97) ** 2
    emax, tmax = tgv3d.peak(t, eps)
    assert emax == pytest.approx(0.0128, rel=1e-6) and tmax == pytest.approx(8.97, abs=1e-6)
    assert np.allclose(tgv3d.dissipation(t, -0.5 * t), 0.5)
