"""Scene parameters and coarse resolutions: bad values are a ConfigError naming the parameter, and a scene built at
a resolution coarser than its metrics were written for still runs (NaN metrics where a quantity has no particles,
never an exception from inside the metric)."""
import math

import numpy as np
import pytest

import warp_sph as ws


@pytest.mark.parametrize("scene,param,value", [
    ("hydrostatic_2d", "g", 0.0), ("dam_break_2d", "g", -9.81), ("davinci_jet", "U", -1.5),
    ("taylor_green_2d", "Re", float("nan")), ("two_layer_hydrostatic_2d", "width", 0), ("davinci_jet", "H_J", "big"),
])
def test_physical_magnitudes_must_be_positive(scene, param, value):
    with pytest.raises(ws.ConfigError, match=rf"parameter {param}=.*: must be a positive finite number"):
        ws.scenes.load(scene, resolution=4, **{param: value})


def test_parameters_that_may_be_zero_are_accepted():
    s = ws.scenes.load("two_layer_hydrostatic_2d", resolution=6, lid_pressure=0.0)  # gauge pressure: zero is valid
    assert s.build().n_fluid > 0


def test_two_layer_metrics_at_a_coarse_resolution(device):
    # width / dx = 4: no lattice column lies 3 dx away from both side walls (the metric's usual band)
    scene = ws.scenes.load("two_layer_hydrostatic_2d", resolution=4)
    sim = ws.Simulation(scene, device=device, quiet=True)
    sim.run(t_end=2e-3)
    m = scene.metrics(sim.snapshot())
    assert math.isfinite(m["max_speed_water"]) and math.isfinite(m["interface_flatness_dx"])
    empty = {k: np.asarray(v)[:0] if isinstance(v, np.ndarray) and v.ndim and len(v) == len(sim.snapshot()["x"])
             else v for k, v in sim.snapshot().items()}
    assert all(math.isnan(v) for k, v in scene.metrics(empty).items() if k != "mixed_particles")


def test_dam_break_3d_builds_at_a_coarse_resolution():
    # the tank's wall layers (a few dx) must fit the domain however coarse dx is
    ps = ws.scenes.load("dam_break_3d", resolution=2).build()
    assert ps.n_fluid > 0 and ps.n_wall > 0


def test_run_goes_on_when_every_fluid_particle_has_left(device):
    # a block of fluid moving at 2 m/s through an outlet: once it has all left, the outputs record that instead of
    # calling the scene's metrics on an empty set (whose max() would raise)
    s = ws.Scene(dim=2, dx=0.02, gravity=(0, 0, 0), model=ws.Model(c0=20.0, U_max=2.0))
    s.add_fluid_box((0.0, 0.0), (0.2, 0.2), velocity=(2.0, 0.0))
    s.add_outlet((0.3, -0.1), (0.3, 0.3), "+x")
    s.set_domain((-0.2, -0.3), (0.6, 0.5))
    s.metrics = lambda snap: {"front": float(snap["x"][snap["kind"] == 0, 0].max())}
    sim = ws.Simulation(s, device=device, quiet=True)
    sim.run(t_end=0.3, output_every=0.05)
    assert sim.status == "ok" and sim.n_fluid == 0
    hist = sim.metrics_history
    assert hist[1]["front"] < 0.3  # fluid still upstream of the outlet plane at t = 0.05 s
    assert hist[-1].get("no_fluid_particles") is True and "front" not in hist[-1]
