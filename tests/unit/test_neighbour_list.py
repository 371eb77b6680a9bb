"""The Verlet neighbour list (kernels/neighbours.py) against the hash-grid path of the same kernels.

Why bitwise: the list stores the neighbours in the hash-grid query order (the radius-(R + s) query visits the cells of
the radius-R query in the same nested order), and each pair function keeps its own cut-off test, so a list rebuilt at
every stage (skin 0) gives bitwise the sums of the hash-grid loop: a list that misses, repeats or reorders a neighbour,
or a periodic image shifted differently, shows.  With a skin the list is reused for some stages: its order is the grid
order at the build, which differs from the current grid order only where a particle changed cell since; the same terms
then enter a float32 sum in another order, a relative difference of ~ n_neighbours x 6e-8 per sum (~1e-6), grown over
the steps; here it is measured below 1e-5 of each field's scale.  (The kernels before the one neighbour loop are timed
and compared from their commit's tree: benchmarks/speed/ab_step.sh.)"""
import numpy as np
import pytest
import warp as wp

import warp_sph as ws
from warp_sph import scenes

FIELDS = ("x", "v", "rho_perturbation", "p", "free_surface", "shift_velocity", "lambda")
GRID = ws.Performance(neighbour_list=False, reorder_every=0)
LIST_EVERY_STAGE = ws.Performance(neighbour_list=True, verlet_skin=0.0, reorder_every=0)
LIST = ws.Performance(neighbour_list=True, reorder_every=0)


def _run(scene_name, res, perf, steps, check_every=5):
    sim = ws.Simulation(scenes.load(scene_name, resolution=res), device="cpu", quiet=True, performance=perf,
                        check_every=check_every)
    sim.advance(steps)
    return sim, sim.snapshot()


# dam break 2D/3D (walls, free surface), periodic Taylor-Green, open boundaries (channel), two phases (Rayleigh-Taylor)
SCENES = [("dam_break_2d", 10, 10), ("taylor_green_2d", 16, 6), ("channel_2d", 8, 10), ("rayleigh_taylor_2d", 12, 8),
          ("dam_break_3d", 8, 4)]


@pytest.mark.parametrize("scene_name,res,steps", SCENES)
def test_list_matches_the_hash_grid_path(scene_name, res, steps):
    grid_sim, grid = _run(scene_name, res, GRID, steps)
    l0_sim, l0 = _run(scene_name, res, LIST_EVERY_STAGE, steps)
    l_sim, lst = _run(scene_name, res, LIST, steps)
    assert grid_sim.solver.nlist is None and l0_sim.solver.nlist is not None and l_sim.solver.list_note is None
    n_stages = len(l0_sim.solver.stages) + 1
    assert l0_sim.solver.nlist.builds_count() >= steps * n_stages  # skin 0: rebuilt at every stage (moving fluid)
    assert l_sim.solver.nlist.builds_count() < steps * n_stages  # skin 0.1 R: reused
    for k in FIELDS:
        assert np.array_equal(grid[k], l0[k]), f"list rebuilt every stage: {k}"
        a, b = grid[k].astype(np.float64), lst[k].astype(np.float64)
        scale = max(float(np.abs(a).max()), 1e-30)
        err = float(np.abs(a - b).max())
        assert err <= 1e-5 * scale, f"list with skin: {k} differs by {err:.3g} (scale {scale:.3g})"


def test_list_rebuilds_when_particles_move_and_matches_grid():
    # move every particle by 0.6 s after a build: the device check must rebuild (else pairs within R are missed)
    sims = {}
    for name, perf in (("grid", GRID), ("list", LIST)):
        sim = ws.Simulation(scenes.load("dam_break_2d", resolution=10), device="cpu", quiet=True, performance=perf)
        s = sim.solver
        s.evaluate(reduce_stats=False)
        rng = np.random.default_rng(1)
        x = s.state.x.numpy()[: s.n].astype(np.float64)
        fl = s.state.kind.numpy()[: s.n] == 0
        step = 0.6 * 0.1 * float(s.prm.R)
        d = rng.normal(size=x.shape)
        d[:, 2] = 0.0
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        x[fl] += step * d[fl]
        s.state.load(x, s.state.v.numpy()[: s.n], s.state.rhop.numpy()[: s.n])
        b0 = s.nlist.builds_count() if s.nlist is not None else 0
        s.evaluate(reduce_stats=False)  # no invalidate: the displacement check alone must trigger the rebuild
        if s.nlist is not None:
            assert s.nlist.builds_count() == b0 + 1
        sims[name] = s
    g, l = sims["grid"], sims["list"]
    for a in ("drho_dt", "dv_dt", "lam", "norm_D", "nneigh"):
        assert np.array_equal(getattr(g.scratch, a).numpy(), getattr(l.scratch, a).numpy()), a


def test_list_overflow_grows_the_list_and_repeats_the_steps():
    """A list too short for the crowding of the flow (12 slots; dam_break_2d has ~40 within R + s) is grown at the
    host check and the batch repeated from its start: the run equals one with a list long enough from the start."""
    scene = scenes.load("dam_break_2d", resolution=10)
    short = ws.Simulation(scene, device="cpu", quiet=True, check_every=3,
                          performance=ws.Performance(neighbour_list=True, max_neighbours=12, reorder_every=0))
    short.advance(6)
    ample = ws.Simulation(scene, device="cpu", quiet=True, check_every=3, performance=LIST)
    ample.advance(6)
    nl = short.solver.nlist
    assert nl.max_n > 12 and nl.overflowed() is None
    assert len(short.notes) == 1 and "neighbour list overflow" in short.notes[0] and f"holds {nl.max_n}" in short.notes[0]
    a, b = short.snapshot(), ample.snapshot()
    assert short.step_count == ample.step_count == 6 and a["time"] == b["time"]
    for k in FIELDS:
        assert np.array_equal(a[k], b[k]), k


def test_list_past_the_slot_limit_is_a_capacity_error(monkeypatch, tmp_path):
    from warp_sph import run_guard

    monkeypatch.setattr(run_guard, "MAX_LIST_SLOTS", 16)
    perf = ws.Performance(neighbour_list=True, max_neighbours=12, reorder_every=0)
    sim = ws.Simulation(scenes.load("dam_break_2d", resolution=10), device="cpu", quiet=True, performance=perf,
                        check_every=1, out_dir=str(tmp_path / "run"))
    with pytest.raises(ws.CapacityError) as e:
        sim.advance(1)
    assert "neighbour list overflow" in str(e.value) and "neighbour_list=False" in str(e.value)
    assert e.value.last_good_path is not None and sim.step_count == 0  # the state before the batch, kept as last_good.h5


def test_default_list_size_and_memory():
    sim = ws.Simulation(scenes.load("dam_break_3d", resolution=8), device="cpu", quiet=True,
                        performance=ws.Performance(neighbour_list=True))
    nl = sim.solver.nlist
    # 3D, R = 4 dx (h = 2 dx, decision 020), s = 0.1 R: 4/3 pi 4.4^3 = 357 lattice points, x 1.3 + 8
    assert nl.max_n == 472 and nl.idx.dtype == wp.int32
    assert nl.idx.shape[1:] == (nl.max_n, 32)
    # the list costs 4 B per slot and particle (plus count and the build positions)
    assert nl.nbytes / sim.solver.capacity < 4 * nl.max_n + 32
    sim.advance(1)
    c = nl.count.numpy()[: sim.solver.n]
    assert c.max() <= nl.max_n and c[sim.solver.state.kind.numpy()[: sim.solver.n] == 0].min() > 0


def test_periodic_box_too_small_falls_back_to_grid():
    # period 1 = 2.5 R (R = 4 dx): above the 2 R the images need, below the 2 (R + s) = 3 R of a 0.5 R skin
    sc = ws.Scene(dim=2, dx=0.1, model=ws.Model(c0=10.0, U_max=1.0, free_surface=False))
    sc.add_fluid_box((0, 0), (1, 1))
    sc.set_periodic(x=True, y=True)
    sc.set_domain((0, 0), (1, 1))
    sim = ws.Simulation(sc, device="cpu", quiet=True, performance=ws.Performance(neighbour_list=True, verlet_skin=0.5))
    assert sim.solver.nlist is None and "period" in sim.solver.list_note


@pytest.mark.parametrize("bad", [dict(neighbour_list="yes"), dict(verlet_skin=-0.1), dict(verlet_skin=True),
                                 dict(max_neighbours=0), dict(max_neighbours=2.5), dict(verlet_skip_grid=None)])
def test_bad_neighbour_settings(bad):
    with pytest.raises(ws.ConfigError) as e:
        ws.Performance(**bad)
    assert next(iter(bad)) in str(e.value)


def test_defaults_by_device():
    assert ws.Performance().resolved(wp.get_device("cpu"), 20).neighbour_list is False
    assert ws.Performance.reference().neighbour_list is False
