"""The free-surface band of the pressure force (docs/model.md#surface-band): a particle in tension a few rows
below the surface.

With the switch p_j + |p_i| a particle whose pressure is negative and whose kernel support is truncated by the
surface is pushed *out* by -|p_i| sum grad W V_j (that sum points into the fluid): the runaway that made the
2D slug impact (tests/stability/test_stability_surface_band.py) blow up.  The "plus" form in the band pulls it back in.  With surface_band="lambda" the
band is lambda_i < lambda_candidate and misses particles two rows down (lambda ~ 0.94); "detected" uses Marrone's
surface + vicinity classes (Sun 2018's free-surface region) and covers them."""
import numpy as np
import pytest

import warp_sph as ws
from warp_sph import Kind, SurfaceClass, scenes
from warp_sph.open_boundary_setup import tait_density

G = 9.81


def _vertical_acceleration_of_a_particle_in_tension(band):
    ps = scenes.load("hydrostatic_2d", resolution=16, model={"surface_band": band}).build()
    fl = np.where(ps.kind == Kind.FLUID)[0]
    ztop, xmid = ps.x[fl, 1].max(), np.median(ps.x[fl, 0])
    k = fl[np.argmin(np.abs(ps.x[fl, 1] - (ztop - 2 * ps.dx)) + np.abs(ps.x[fl, 0] - xmid))]  # two rows down
    m = ps.model
    p_target = -5.0 * m.rho0 * G * 1.0  # -5 rho g H: deep tension
    ps.rhop[k] = tait_density(p_target, m.rho0, m.c0, m.gamma) - m.rho0
    sim = ws.Simulation(ps, device="cpu", quiet=True)
    sim.solver.evaluate(reduce_stats=False)
    sc, st = sim.solver.scratch, sim.solver.state
    i = int(np.argmin(np.linalg.norm(st.x.numpy() - ps.x[k], axis=1)))
    assert abs(st.p.numpy()[i] / p_target - 1.0) < 1e-3
    return float(sc.lam.numpy()[i]), int(sc.fs.numpy()[i]), float(sc.dv_dt.numpy()[i][1])


def test_a_vicinity_particle_in_tension_is_pushed_out_by_the_lambda_band_and_held_by_the_detected_one():
    lam, fs, a_lambda = _vertical_acceleration_of_a_particle_in_tension("lambda")
    assert lam > 0.75 and fs == SurfaceClass.VICINITY  # outside the lambda band, but a vicinity particle: the case in point
    lam2, fs2, a_detected = _vertical_acceleration_of_a_particle_in_tension("detected")
    assert (lam2, fs2) == pytest.approx((lam, fs))
    # lambda band: the switch pushes it up, towards the surface, against gravity (measured +16 m/s^2)
    assert a_lambda > 0.5 * G
    # detected band: the plus form pulls it back into the fluid (measured -15 m/s^2, i.e. beyond gravity)
    assert a_detected < -G
    # the default ("auto") is the detected band wherever the detection runs
    assert _vertical_acceleration_of_a_particle_in_tension("auto")[2] == pytest.approx(a_detected)


def test_surface_band_is_validated():
    with pytest.raises(ws.ConfigError, match="surface_band"):
        ws.Model(c0=10.0, U_max=1.0, surface_band="band")
    with pytest.raises(ws.ConfigError, match="free-surface detection"):
        ws.Model(c0=10.0, U_max=1.0, surface_band="detected", free_surface=False)
