"""Performance settings must not change the physics: the surface scatter, the physical reorder by grid
cell and the CUDA graph give the reference path's particle fields (bitwise where the summation order is the same,
else within float32 round-off), and output stays in particle-id order."""
import numpy as np
import pytest

import warp_sph as ws
from warp_sph import SurfaceClass, scenes

FIELDS = ("x", "v", "rho_perturbation", "p", "free_surface", "shift_velocity", "lambda")


def _run(scene_name, res, perf, device, steps=30, **scene_kw):
    scene = scenes.load(scene_name, resolution=res, **scene_kw)
    sim = ws.Simulation(scene, device=device, quiet=True, performance=perf, check_every=5)
    sim.advance(steps)
    return sim, sim.snapshot()


def _close(a, b, what):
    for k in FIELDS:
        scale = max(float(np.abs(a[k]).max()), 1e-30)
        err = float(np.abs(a[k].astype(np.float64) - b[k].astype(np.float64)).max())
        # float32 round-off grown over the steps; a wrong permutation gives O(1) differences
        assert err <= 1e-4 * scale, f"{what}: {k} differs by {err:.3g} (scale {scale:.3g})"


# Taylor-Green: 10 steps.  Since the nu^delta cap (docs/decisions/001-nu-delta-cap.md) it runs at the acoustic dt, 67x
# the old delta-limited one: 30 steps reach t = 0.35 (was 0.005) and the summation-order round-off grows to 2.5e-4 of
# rho' (the same with the classical delta at that dt); 10 steps reach t = 0.115 with 1.5e-5
@pytest.mark.parametrize("scene_name,res,steps", [("dam_break_2d", 10, 30), ("taylor_green_2d", 16, 10)])
def test_optimised_path_matches_reference(scene_name, res, steps, device):
    ref_sim, ref = _run(scene_name, res, ws.Performance.reference(), device, steps=steps)
    opt_sim, opt = _run(scene_name, res, ws.Performance(reorder_every=5, grid_cell_factor=0.5, block_dim=64), device,
                        steps=steps)
    assert not np.array_equal(opt_sim.solver.state.id.numpy(), np.arange(opt_sim.pset.n)), "reorder did nothing"
    assert np.array_equal(opt["id"], np.arange(opt_sim.pset.n))  # output in id order
    for k in ("kind", "mass", "phase"):
        assert np.array_equal(ref[k], opt[k]), k
    assert np.count_nonzero(ref["free_surface"] == SurfaceClass.VICINITY) > 0 or scene_name == "taylor_green_2d"  # vicinity exercised
    _close(ref, opt, scene_name)


def test_surface_scatter_is_bitwise_on_cpu():
    _, ref = _run("dam_break_2d", 10, ws.Performance.reference(), "cpu")
    _, sca = _run("dam_break_2d", 10, ws.Performance(reorder_every=0, surface_scatter=True), "cpu")
    for k in FIELDS:
        assert np.array_equal(ref[k], sca[k]), k


def test_blow_up_restores_reordered_state(tmp_path):
    # a reorder between checks must keep the last-good backup consistent with the static arrays (mass, kind).
    # Bound 0.997: blow-up after ~120 steps (0.9999 tripped in the first check window at the acoustic dt that the
    # nu^delta cap allows, docs/decisions/001-nu-delta-cap.md)
    out = []
    for perf in (ws.Performance.reference(), ws.Performance(reorder_every=1)):
        scene = scenes.load("dam_break_2d", resolution=10, model={"rho_ratio_bounds": (0.997, 2.0)})
        sim = ws.Simulation(scene, device="cpu", quiet=True, performance=perf, check_every=2)
        with pytest.raises(ws.SimulationBlowUp) as e:
            sim.run(t_end=0.5)
        assert "#" in str(e.value) and sim.step_count > 2
        d = e.value.diagnostics["density ratio out of bounds"]
        assert d["rho_ratio_range"][0] <= d["rho_ratio_range"][1] < 0.997, d  # the flagged values themselves
        # the reported particle is found by id, so a reorder between the detection and the check cannot swap it
        # for another (the arrays were in grid order when the kernel flagged it)
        assert d["rho_ratio"] < 0.9975, d  # (a stale index named an in-bounds particle: 0.93 in the davinci_jet)
        # where it is: its free-surface class, lambda and neighbour count (an isolated splash and a particle inside
        # the fluid are different failures)
        assert d["free_surface_class"] in ("interior", "vicinity", "surface", "splash") and d["neighbours"] >= 0, d
        assert "free surface class" in str(e.value) and "neighbours" in str(e.value)
        # the batch is replayed one step at a time: the report names the first step that flagged a particle
        assert sim.step_count < d["first_step"] <= sim.step_count + 2, (d, sim.step_count)
        assert f"first flagged at step {d['first_step']}" in str(e.value)
        out.append((sim.step_count, sim.snapshot()))
    (s_ref, ref), (s_opt, opt) = out
    assert s_ref == s_opt
    assert np.array_equal(opt["id"], np.arange(len(opt["id"])))
    for k in ("mass", "kind"):
        assert np.array_equal(ref[k], opt[k]), k
    # a few steps (a reorder at every check before the blow-up): round-off at most; a wrong permutation of the
    # restored backup would give O(1) differences
    for k in ("x", "v", "rho_perturbation"):
        assert np.abs(ref[k] - opt[k]).max() <= 1e-5 * np.abs(ref[k]).max(), k


@pytest.mark.parametrize("bad", [dict(reorder_every=-1), dict(reorder_every=1.5), dict(cuda_graph="yes"),
                                 dict(surface_scatter=None), dict(grid_cell_factor=0.1), dict(grid_cell_factor="x"),
                                 dict(block_dim=100), dict(block_dim=True)])
def test_bad_performance_settings(bad):
    with pytest.raises(ws.ConfigError) as e:
        ws.Performance(**bad)
    assert next(iter(bad)) in str(e.value)


def test_reorder_puts_fluid_first_in_cell_order():
    scene = scenes.load("dam_break_2d", resolution=10)
    sim = ws.Simulation(scene, device="cpu", quiet=True, performance=ws.Performance(reorder_every=1), check_every=1)
    sim.advance(2)
    st = sim.solver.state
    kind, ids = st.kind.numpy(), st.id.numpy()
    nf = sim.pset.n_fluid
    assert np.all(kind[:nf] == 0) and np.all(kind[nf:] != 0)
    assert np.array_equal(np.sort(ids), np.arange(sim.pset.n))  # a permutation: nothing lost or duplicated
