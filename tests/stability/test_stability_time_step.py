"""Stability suite: time step above the acoustic CFL limit.

A fixed Model.dt = 4 h/c0 for RK4 and 2.5 h/c0 for RK2 (above the largest acoustic Courant numbers, 2.0 and 0.5, the
Model accepts) must diverge and be caught by the blow-up detector with a clear message (time, step, dt, what went wrong
and where), the simulation reset to its last good state; the adaptive step (docs/model.md#time-step) runs the same
physical time.
"""
import os

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import scenes
from warp_sph.model import CFL_ACOUSTIC_MAX


def _scene(dt_factor=None, integrator="rk4"):
    base = scenes.load("hydrostatic_2d", resolution=10)
    h, c0 = base.model.smoothing_length(2, base.dx), base.model.c0
    over = {"integrator": integrator}
    if integrator != "rk4":
        over["cfl_acoustic"] = CFL_ACOUSTIC_MAX[integrator]
    if dt_factor is not None:
        over["dt"] = dt_factor * h / c0
        over["dt_unsafe"] = True  # run it: the point is the blow-up detector (unset, the run is refused up front)
    return scenes.load("hydrostatic_2d", resolution=10, model=over), h, c0


@pytest.mark.parametrize("integrator", ["rk4", "rk2"])
def test_dt_above_cfl_is_caught(device, integrator, tmp_path):
    # RK4 is stable on the imaginary axis up to 2 sqrt(2): with the nu^delta cap (docs/decisions/001-nu-delta-cap.md)
    # the acoustic limit is the one that binds, so RK4 needs a step well above it to diverge; RK2 has no imaginary-axis
    # stability
    factor = 4.0 if integrator == "rk4" else 2.5
    assert factor > CFL_ACOUSTIC_MAX[integrator]
    scene, h, c0 = _scene(factor, integrator)
    dt = scene.model.dt
    t_end = 200 * dt
    sim = ws.Simulation(scene, device=device, quiet=True, out_dir=str(tmp_path))
    with pytest.raises(ws.SimulationBlowUp) as info:
        sim.run(t_end=t_end, output_every=50 * dt)
    msg = str(info.value)
    first = msg.splitlines()[0]
    assert first.startswith("simulation blew up between t=") and "(step " in first and "dt=" in first, msg
    assert any(k in msg for k in ("NaN or infinite value", "density ratio out of bounds", "left the domain")), msg
    assert sim.status == "blew_up"
    # reset to the last good state, which is on disk and finite
    snap = sim.snapshot()
    assert np.all(np.isfinite(snap["x"])) and sim.time < t_end
    assert info.value.last_good_path and os.path.exists(info.value.last_good_path), msg

    # the adaptive step runs the same physical time without blow-up, within the acoustic limit
    adaptive, _, _ = _scene(None, integrator)
    sim = ws.Simulation(adaptive, device=device, quiet=True)
    sim.run(t_end=t_end, output_every=50 * dt)
    assert sim.status == "ok" and sim.time == pytest.approx(t_end, rel=1e-6)
    dt_mean = sim.time / sim.step_count
    cfl = dt_mean * c0 / h
    assert cfl <= adaptive.model.cfl_acoustic * 1.0001, f"adaptive dt c0/h = {cfl:.3g}"
    assert sim.metrics_history[-1]["kinetic_energy_ratio"] < 1e-3


@pytest.mark.parametrize("integrator", ["rk4", "rk2"])
def test_dt_above_cfl_is_refused_before_the_run(integrator):
    # without dt_unsafe the same settings are a configuration error naming Model.dt and the stable bound
    base = scenes.load("hydrostatic_2d", resolution=10)
    h, c0 = base.model.smoothing_length(2, base.dx), base.model.c0
    cmax = CFL_ACOUSTIC_MAX[integrator]
    over = {"integrator": integrator, "cfl_acoustic": min(1.0, cmax)}
    bad = scenes.load("hydrostatic_2d", resolution=10, model=dict(over, dt=1.05 * cmax * h / c0))
    with pytest.raises(ws.ConfigError, match=r"Model\.dt=.* is CFL-unsafe") as info:
        ws.Simulation(bad, device="cpu", quiet=True)
    assert f"dt <= {cmax * h / c0:.3g} s" in str(info.value)
    ok = scenes.load("hydrostatic_2d", resolution=10, model=dict(over, dt=0.95 * cmax * h / c0))
    ws.Simulation(ok, device="cpu", quiet=True)  # just below the bound: accepted
