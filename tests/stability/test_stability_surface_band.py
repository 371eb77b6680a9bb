"""Stability suite: free-surface water in tension after a plunging impact (scene slug_impact_2d).

A water slug at 4 m/s (the davinci_jet impact speed) into a pool: the impact's pressure wave and the sheets it throws
up (in 2D the run-up on the tank's side walls) put free-surface water into tension.  With the pressure force's
free-surface band taken as lambda_i < lambda_candidate (surface_band="lambda"), particles a few rows inside such a
surface (lambda above 0.75, Marrone's "vicinity" class) keep the tensile switch p_j + |p_i|: in tension,
-|p_i| sum grad W V_j pushes them out of the fluid, which lowers their density further (tests/unit/
test_surface_band.py measures the force), and the run blows up: measured at W/dx = 20 at t = 0.37 s, 38 particles
at rho/rho0 0.70-0.80 in the sheet on the left wall (x = 0.007 m, z = 1.34 m; the blow-up report names class,
lambda and neighbours); at W/dx = 40 at 0.22 s, also at C_ac = 1.0 (not a time-step matter).  With the detected
band (surface + vicinity + splash, Sun 2018; the default "auto") the run goes on (to 1.0 s at 20, 0.6 s at 40).
Those measurements had the shifting's M3 term on, an energy source on its own (docs/decisions/019-m3-off-with-m2.md);
with M3 off, the default since, the lambda band too reaches T_END here, so the lambda band's failure is shown with M3
on, the model it was measured with.
"""
import numpy as np
import pytest

import warp_sph as ws
from warp_sph import scenes

RES = 20
T_END = 0.45  # past the lambda band's blow-up (0.37 s at this resolution)


def _run(device, band, **model):
    scene = scenes.load("slug_impact_2d", resolution=RES, model={"surface_band": band, **model})
    sim = ws.Simulation(scene, device=device, quiet=True)
    try:
        sim.run(t_end=T_END, output_every=0.05)
        blew = None
    except ws.SimulationBlowUp as e:
        blew = str(e)
    return sim, blew


def test_slug_impact_blows_up_with_the_lambda_band_and_holds_with_the_detected_one(device):
    weak, blew = _run(device, "lambda", shifting_m3=True)
    assert blew is not None, "the lambda band was expected to blow up (measured at t = 0.37 s)"
    assert "density ratio out of bounds" in blew or "NaN" in blew, blew
    assert weak.time < T_END

    sim, blew = _run(device, "auto")
    assert blew is None, blew
    assert sim.time == pytest.approx(T_END, rel=1e-6)
    hist = sim.metrics_history
    rho_min = min(m["rho_ratio_min"] for m in hist)
    rho_max = max(m["rho_ratio_max"] for m in hist)
    # the water hammer of the first contact (rho c0 U = 200 kPa, i.e. rho/rho0 ~ 1.04 with gamma = 7) bounds the
    # compression; the tension stays of the same order, far from the blow-up bound 0.8
    assert 0.93 < rho_min and rho_max < 1.08, (rho_min, rho_max)
    # no runaway: the fastest particle stays within twice the impact speed once the first contact is over
    v_late = max(m["max_speed"] for m in hist if m["time"] > 0.1)
    assert v_late < 2.0 * sim.scene.info["speed"], v_late
    assert np.isfinite(hist[-1]["far_level"])
