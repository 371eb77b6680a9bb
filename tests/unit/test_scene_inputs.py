"""Scene parameters and coarse resolutions: bad values are a ConfigError naming the parameter, and a scene built at
a resolution coarser than its metrics were written for still runs (NaN metrics where a quantity has no particles,
never an exception from inside the metric)."""
import math

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import Kind, scenes


@pytest.mark.parametrize("scene,param,value", [
    ("hydrostatic_2d", "g", 0.0), ("dam_break_2d", "g", -9.81), ("davinci_jet", "U", -1.5),
    ("taylor_green_2d", "Re", float("nan")), ("two_layer_hydrostatic_2d", "width", 0), ("davinci_jet", "H_J", "big"),
    ("elliptic_drop_2d", "R", -1.0),
])
def test_physical_magnitudes_must_be_positive(scene, param, value):
    with pytest.raises(ws.ConfigError, match=rf"parameter {param}=.*: must be a positive finite number"):
        scenes.load(scene, resolution=4, **{param: value})


@pytest.mark.parametrize("kwargs,match", [
    ({"resolution": float("nan")}, r"resolution must be a positive number, got nan"),
    ({"resolution": True}, r"resolution must be a positive number, got True"),
    ({"resolution": 6, "model": {"cfl_acustic": 0.5}}, r"unknown key\(s\) \['cfl_acustic'\].*did you mean 'cfl_acoustic'"),
    ({"resolution": 6, "model": [("c0", 20.0)]}, r"model must be a dict"),
])
def test_load_rejects_bad_resolution_and_model_keys(kwargs, match):
    # the Python API's counterpart of the CLI's --set check: a ConfigError naming the key, not Model's TypeError
    with pytest.raises(ws.ConfigError, match=match):
        scenes.load("dam_break_2d", **kwargs)


def test_elliptic_drop_needs_a_strain_rate_and_particles():
    with pytest.raises(ws.ConfigError, match=r"parameter A0=0.0: must be a non-zero finite number"):
        scenes.load("elliptic_drop_2d", resolution=10, A0=0.0)
    with pytest.raises(ws.ConfigError, match=r"elliptic_drop_2d.*resolution too coarse"):
        scenes.load("elliptic_drop_2d", resolution=0.6)


def test_parameters_that_may_be_zero_are_accepted():
    s = scenes.load("two_layer_hydrostatic_2d", resolution=6, lid_pressure=0.0)  # gauge pressure: zero is valid
    assert s.build().n_fluid > 0


def test_two_layer_metrics_at_a_coarse_resolution(device):
    # width / dx = 4: no lattice column lies 3 dx away from both side walls (the metric's usual band)
    scene = scenes.load("two_layer_hydrostatic_2d", resolution=4)
    sim = ws.Simulation(scene, device=device, quiet=True)
    sim.run(t_end=2e-3)
    m = scene.metrics(sim.snapshot())
    assert math.isfinite(m["max_speed_water"]) and math.isfinite(m["interface_flatness_dx"])
    empty = {k: np.asarray(v)[:0] if isinstance(v, np.ndarray) and v.ndim and len(v) == len(sim.snapshot()["x"])
             else v for k, v in sim.snapshot().items()}
    assert all(math.isnan(v) for k, v in scene.metrics(empty).items() if k != "mixed_particles")


def test_dam_break_3d_builds_at_a_coarse_resolution():
    # the tank's wall layers (a few dx) must fit the domain however coarse dx is
    ps = scenes.load("dam_break_3d", resolution=2).build()
    assert ps.n_fluid > 0 and ps.n_wall > 0


def test_run_goes_on_when_every_fluid_particle_has_left(device):
    # a block of fluid moving at 2 m/s through an outlet: once it has all left, the outputs record that instead of
    # calling the scene's metrics on an empty set (whose max() would raise)
    s = ws.Scene(dim=2, dx=0.02, gravity=(0, 0, 0), model=ws.Model(c0=20.0, U_max=2.0))
    s.add_fluid_box((0.0, 0.0), (0.2, 0.2), velocity=(2.0, 0.0))
    s.add_outlet((0.3, -0.1), (0.3, 0.3), "+x")
    s.set_domain((-0.2, -0.3), (0.6, 0.5))
    s.metrics = lambda snap: {"front": float(snap["x"][snap["kind"] == Kind.FLUID, 0].max())}
    sim = ws.Simulation(s, device=device, quiet=True)
    sim.run(t_end=0.3, output_every=0.05)
    assert sim.status == "ok" and sim.n_fluid == 0
    hist = sim.metrics_history
    assert hist[1]["front"] < 0.3  # fluid still upstream of the outlet plane at t = 0.05 s
    assert hist[-1].get("no_fluid_particles") is True and "front" not in hist[-1]


def test_too_coarse_or_inconsistent_geometry_names_scene_and_resolution():
    with pytest.raises(ws.ConfigError, match=r"scene 'dam_break_2d' at resolution 1: .*no particle fits"):
        scenes.load("dam_break_2d", resolution=1)
    # a tank shorter than the water column: the fluid reaches into the tank's wall layers
    with pytest.raises(ws.ConfigError, match=r"scene 'dam_break_2d': fluid box .* overlaps the wall layers .* \+x face"):
        scenes.load("dam_break_2d", resolution=40, tank_length=0.01).build()


def test_a_resolution_beyond_host_memory_is_a_config_error():
    # 1e5 per column in 2D: ~5e9 particles, counted before any is built
    with pytest.raises(ws.ConfigError, match=r"scene 'hydrostatic_2d': add_fluid_box .* needs 2e\+10 particles at "
                                             r"dx=1e-05 m: about .* of host memory"):
        scenes.load("hydrostatic_2d", resolution=100000)


@pytest.mark.parametrize("h_factor", [0.2, 0.99])
def test_kernel_support_below_two_spacings_is_refused(h_factor):
    with pytest.raises(ws.ConfigError, match=r"Model.h_factor=.*too few neighbours.*minimum 1.0"):
        ws.Model(h_factor=h_factor)
    assert ws.Model(h_factor=1.0).h_factor == 1.0


@pytest.mark.parametrize("capacity", [10**12, 3.5, 0])
def test_capacity_outside_int32_slots_is_refused(capacity):
    with pytest.raises(ws.ConfigError, match=r"capacity must be a whole number of particle slots"):
        ws.Simulation(scenes.load("hydrostatic_2d", resolution=6), device="cpu", quiet=True, capacity=capacity)


def test_device_arrays_beyond_memory_are_a_config_error():
    # 2**31 - 2 slots of every per-particle array: tens of GB, refused by the allocator -> one message, no traceback
    with pytest.raises(ws.ConfigError, match=r"device cpu: not enough memory for .* particles \(capacity"):
        ws.Simulation(scenes.load("hydrostatic_2d", resolution=6), device="cpu", quiet=True, capacity=2**31 - 2)


@pytest.mark.parametrize("velocity", [(1, 2, 3, 4), (1, 2, 3), (1.0, float("inf")), "fast"])
def test_a_constant_velocity_of_the_wrong_size_is_refused_when_added(velocity):
    sc = ws.Scene(dim=2, dx=0.1)
    with pytest.raises(ws.ConfigError, match=r"add_fluid_box velocity must be None, a vector of 2"):
        sc.add_fluid_box((0, 0), (1, 1), velocity=velocity)
    sc.add_fluid_box((0, 0), (1, 1), velocity=(1.0, 0.0, 0.0))  # a 3-vector with zero z is a 2D vector


def test_a_periodic_box_shorter_than_two_supports_says_how_many_spacings_it_needs():
    with pytest.raises(ws.ConfigError, match=r"scene 'taylor_green_2d': periodic length along x .* 8 particle spacings "
                                             r"or more across it \(a finer resolution\), 5 now"):
        scenes.load("taylor_green_2d", resolution=5).build()


def test_linear_fit_of_too_few_points_is_nan():
    assert all(math.isnan(v) for v in ws.analysis.linear_fit([], []))
    assert all(math.isnan(v) for v in ws.analysis.linear_fit([1.0, 1.0], [2.0, 3.0]))
    a, b, r2 = ws.analysis.linear_fit([0.0, 1.0, 2.0], [1.0, 3.0, 5.0])
    assert (a, b) == pytest.approx((1.0, 2.0)) and r2 == pytest.approx(1.0)


def test_simulation_rejects_unusable_out_dir_save_path_and_step_count(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    scene = scenes.load("dam_break_2d", resolution=6)
    with pytest.raises(ws.ConfigError, match=r"out_dir .*a_file/run' cannot be created"):
        ws.Simulation(scene, device="cpu", quiet=True, out_dir=str(blocker / "run"))
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    with pytest.raises(ws.ConfigError, match=r"save: the folder of path .*a_file' cannot be created"):
        sim.save(str(blocker / "snap.h5"))
    with pytest.raises(ws.ConfigError, match=r"n_steps must be a whole number of steps >= 0, got -3"):
        sim.advance(-3)


def test_snapshot_in_solver_order_holds_the_same_particles(device):
    # snapshot(order="solver") skips the id reorder: sorted by id it must equal the id-ordered snapshot field by field,
    # and be a copy (on the CPU a.numpy() is the device memory itself)
    sim = ws.Simulation(scenes.load("dam_break_2d", resolution=10), device=device, quiet=True).run(t_end=0.02)
    a, b = sim.snapshot(), sim.snapshot(order="solver")
    o = np.argsort(b["id"], kind="stable")
    arrays = [k for k, v in a.items() if isinstance(v, np.ndarray) and v.ndim > 0 and len(v) == len(o)]
    assert {"x", "v", "rho", "p", "lambda", "vorticity"} <= set(arrays)
    for k in arrays:
        np.testing.assert_array_equal(a[k], b[k][o], err_msg=k)
    x_full = b["x_full"].copy()
    sim.run(t_end=0.04)  # the fluid moves on; the snapshot must not
    np.testing.assert_array_equal(b["x_full"], x_full)
    with pytest.raises(ws.ConfigError, match="order must be 'id' or 'solver'"):
        sim.snapshot(order="x")


def test_run_hands_order_free_metrics_the_solver_order_snapshot(device, monkeypatch):
    # with metrics alone (no out_dir, no callback) and scene.metrics_any_order, run() skips the id reorder; the
    # metrics must come out as from the id-ordered snapshot (same particles; sums may differ in the last bits)
    scene = scenes.load("dam_break_2d", resolution=10)
    assert scene.metrics_any_order
    sim = ws.Simulation(scene, device=device, quiet=True, performance=ws.Performance(reorder_every=5))
    orders = []
    snapshot = sim.snapshot
    monkeypatch.setattr(sim, "snapshot", lambda order="id": orders.append(order) or snapshot(order=order))
    sim.run(t_end=0.04, output_every=0.02)
    assert orders and set(orders) == {"solver"}
    assert np.any(np.diff(snapshot(order="solver")["id"]) < 0)  # the solver did reorder: the two orders differ
    by_id = scene.metrics(snapshot(order="id"))
    for k, v in scene.metrics(snapshot(order="solver")).items():
        assert v == pytest.approx(by_id[k], rel=1e-6), k
    # a callback may index particles: it gets the id order; so does a scene that does not declare its metrics order-free
    orders.clear()
    sim.run(t_end=0.06, output_every=0.02, callback=lambda s: None)
    assert set(orders) == {"id"}
    orders.clear()
    scene.metrics_any_order = False
    sim.run(t_end=0.08, output_every=0.02)
    assert set(orders) == {"id"}


def test_cavity_lid_choice_and_which_re_has_a_reference(device):
    with pytest.raises(ws.ConfigError, match=r"lid_driven_cavity_2d lid must be 'span' or 'short'"):
        scenes.load("lid_driven_cavity_2d", resolution=10, lid="long")
    from warp_sph import validation as V
    with pytest.raises(ws.ConfigError, match=r"lid_driven_cavity Re must be 100, 400 or 1000"):
        V.lid_driven_cavity(device, quick=True, Re=250.0)
    with pytest.raises(ws.ConfigError, match=r"lid_driven_cavity Re must be 100, 400 or 1000, got 'fast'"):
        V.lid_driven_cavity(device, quick=True, Re="fast")
    for Re, has_error in ((400.0, True), (1000.0, True), (250.0, False)):
        for lid in ("span", "short"):
            s = scenes.load("lid_driven_cavity_2d", resolution=10, Re=Re, lid=lid)
            sim = ws.Simulation(s, device=device, quiet=True)
            sim.advance(2)
            m = s.metrics(sim.snapshot())
            assert ("centreline_u_max_error_over_U" in m) == has_error and "u_min_over_U" in m
            assert ("centreline_v_error_at_ghia_odd_point_over_U" in m) == (Re == 400.0)
            # the lid: every wall particle above the cavity moves at U; "short" leaves the corner blocks at rest
            snap = sim.snapshot()
            top = (snap["kind"] != Kind.FLUID) & (snap["x"][:, 1] > 1.0)
            inside = top & (snap["x"][:, 0] > 0.0) & (snap["x"][:, 0] < 1.0)
            assert np.allclose(snap["v"][inside, 0], 1.0)
            assert np.allclose(snap["v"][top & ~inside, 0], 1.0 if lid == "span" else 0.0)
