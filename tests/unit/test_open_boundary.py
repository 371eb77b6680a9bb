"""Open boundaries (docs/open-boundaries.md): inlet/outlet buffers, the changing particle count, mass
bookkeeping and the channel test (uniform flow through a box with an inlet and an outlet only: the exact solution is
u = U, p = 0)."""

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import Kind, scenes
from warp_sph.io.hdf5 import read_snapshot


def _channel(t_end, res=10, device="cpu", check_every=10, capacity=None, out_dir=None, output_every=None):
    scene = scenes.load("channel_2d", resolution=res)
    sim = ws.Simulation(scene, device=device, quiet=True, check_every=check_every, capacity=capacity,
                        out_dir=out_dir)
    snaps = []

    def keep(s):
        snaps.append((s.snapshot(), dict(s.ob_totals), s.metrics_history[-1]))

    sim.run(t_end=t_end, output_every=output_every or t_end / 4, callback=keep)
    return sim, snaps


def _check_bookkeeping(snaps, rho_U_H):
    s0, tot0, _ = snaps[0]
    f0 = s0["kind"] == Kind.FLUID
    M0, n0 = float(s0["mass"][f0].astype(np.float64).sum()), int(f0.sum())
    for snap, tot, _m in snaps[1:]:
        ids = snap["id"]
        assert len(np.unique(ids)) == len(ids), "duplicated particle ids"
        f = snap["kind"] == Kind.FLUID
        M = float(snap["mass"][f].astype(np.float64).sum())
        flux = tot["mass_in_total"] - tot["mass_out_total"] + tot["mass_back_total"]
        # mass bookkeeping: |M(t) - M(0) - int(m_in - m_out)| < 0.5% M(0) (bookkeeping: round-off only)
        assert abs(M - M0 - flux) < 1e-5 * M0, (M, M0, flux)
        # count: one mass per particle here, so the fluid count follows the same balance
        m1 = float(snap["mass"][f][0])
        assert int(f.sum()) == n0 + round(flux / m1)
        # the inflow is rho U H per second (to within the one lattice layer a check can hold back)
        t = float(snap["time"])
        dx = float(snap["dx"])
        assert abs(tot["mass_in_total"] - rho_U_H * t) <= 1.01 * rho_U_H * dx / 1.0 + 1e-9


def test_channel_uniform_flow_and_bookkeeping():
    sim, snaps = _channel(t_end=8.0)  # two flow-through times
    rho_U_H = 1000.0 * 1.0 * 1.0
    _check_bookkeeping(snaps, rho_U_H)
    m = snaps[-1][2]
    # the exact solution u = U, v = 0, p = 0 away from the ends (within 2%)
    assert abs(m["mean_u_over_U"] - 1.0) < 0.005, m
    assert m["max_u_error_over_U"] < 0.02, m
    assert m["max_v_over_U"] < 0.02, m
    assert m["p_rms_over_rhoU2"] < 0.01, m
    assert snaps[-1][1]["mass_deleted_total"] > 0  # particles were deleted past the outlet buffer
    assert sim.solver.n == snaps[0][0]["kind"].size  # steady: as many spawned as deleted


@pytest.mark.slow
def test_channel_steady_for_20_flow_through_times():
    sim, snaps = _channel(t_end=80.0, output_every=8.0)
    _check_bookkeeping(snaps, 1000.0)
    for _, _, m in snaps[1:]:
        assert abs(m["mean_u_over_U"] - 1.0) < 0.005, m
        assert m["max_u_error_over_U"] < 0.02, m
        assert m["p_rms_over_rhoU2"] < 0.01, m


def test_capacity_overflow_is_a_clear_error(tmp_path):
    scene = scenes.load("channel_2d", resolution=8)
    n = scene.build().n
    sim = ws.Simulation(scene, device="cpu", quiet=True, check_every=5, capacity=n + 3, out_dir=str(tmp_path))
    with pytest.raises(ws.CapacityError) as e:
        sim.run(t_end=2.0)
    assert "capacity" in str(e.value) and "--capacity" in str(e.value)
    assert (tmp_path / "last_good.h5").exists()
    snap = read_snapshot(str(tmp_path / "last_good.h5"))
    assert len(np.unique(snap["id"])) == len(snap["id"])
    with pytest.raises(ws.ConfigError, match="capacity"):
        ws.Simulation(scene, device="cpu", quiet=True, capacity=n - 1)


@pytest.mark.parametrize("call,match", [
    (lambda s: s.add_inlet((0, 0), (0, 1), "+q", speed=1.0), "direction"),
    (lambda s: s.add_inlet((0, 0), (0, 1), "+x", speed=-1.0), "speed"),
    (lambda s: s.add_inlet((0, 0), (0.5, 1), "+x", speed=1.0), "plane"),
    (lambda s: s.add_inlet((0, 0), (0, 1), "+x", speed=1.0, layers=1), "layers"),
    (lambda s: s.add_inlet((0, 0), (0, 1), "+x", speed=1.0, air_fraction=1.5), "air_fraction"),
    (lambda s: s.add_outlet((1, 0), (1, 1), "+x", level=0.5), "gravity"),
    (lambda s: s.add_outlet((1, 0), (1, 1), "+z"), "z"),
])
def test_bad_open_boundary_input(call, match):
    s = ws.Scene(dim=2, dx=0.1, model=ws.Model(c0=10.0))
    with pytest.raises(ws.ConfigError, match=match):
        call(s)


def test_restart_keeps_open_boundaries(tmp_path):
    sim, snaps = _channel(t_end=1.0, res=8, out_dir=str(tmp_path / "a"))
    last = sim.snapshot_files[-1]
    sim2 = ws.Simulation(scenes.load("channel_2d", resolution=8), device="cpu", quiet=True, check_every=10,
                         restart=last)
    assert sim2.solver.open and sim2.ob_totals["mass_in_total"] == pytest.approx(snaps[-1][1]["mass_in_total"])
    sim2.run(t_end=2.0)
    s2 = sim2.snapshot()
    assert len(np.unique(s2["id"])) == len(s2["id"])
    assert sim2.ob_totals["mass_in_total"] == pytest.approx(2000.0, abs=1000.0 * 0.125 * 1.01)
    f = s2["kind"] == Kind.FLUID
    mid = (s2["x"][f][:, 0] > 1.0) & (s2["x"][f][:, 0] < 3.0)
    assert np.max(np.abs(s2["v"][f][mid, 0] - 1.0)) < 0.02


def test_davinci_jet_two_phase_inlet_layout():
    scene = scenes.load("davinci_jet", resolution=5, phases=2, pool_length=3.0, pool_width=2.5)
    ps = scene.build()
    inl = ps.kind == Kind.INLET
    core = inl & (np.abs(ps.x[:, 1] - 0.5 * 2.5 * 0.4) < 0.2) & (np.abs(ps.x[:, 2] - scene.info["H_P"] - 0.7) < 0.2)
    frame = inl & ~core
    assert np.all(ps.phase[frame] == 1)  # the air frame around the water section (seed Fig. 6)
    air = np.mean(ps.phase[core] == 1)
    assert 0.05 < air < 0.4  # ~20% of the jet's lattice sites (few sites at this resolution)
    sim = ws.Simulation(ps, device="cpu", quiet=True, check_every=4)
    sim.advance(8)
    s = sim.snapshot()
    assert np.all(np.isfinite(s["x"])) and len(np.unique(s["id"])) == len(s["id"])


def test_davinci_jet_single_phase_runs_at_resolution_10():
    # the Da Vinci jet (CPU part): the paper's scene at H_J/dx = 10, a short run
    scene = scenes.load("davinci_jet", resolution=10)
    sim = ws.Simulation(scene, device="cpu", quiet=True, check_every=3)
    sim.advance(3)
    s = sim.snapshot()
    inl = s["kind"] == Kind.INLET
    u_in = s["v"][inl][:, 0]
    # the sluice-gate profile (docs/open-boundaries.md#davinci-jet): mean U over the section, slower in the boundary
    # layer at the bottom
    assert float(u_in.mean()) == pytest.approx(1.5, rel=0.02)
    assert u_in.max() > 1.5 > u_in.min()
    m = scene.metrics(s)
    assert m["max_speed"] < 0.2  # the pool starts at rest with hydrostatic density and stays so
    assert m["pool_level"] == pytest.approx(scene.info["H_P"], abs=0.04)
    assert np.all(np.isfinite(s["x"]))


def _fling_one_past_the_top(sim):
    """One fluid particle of the channel put above its top wall, moving up out of the domain at 2 m/s."""
    st = sim.solver.state
    n = st.n
    kind, x, v = st.kind.numpy()[:n], st.x.numpy(), st.v.numpy()
    i = int(np.flatnonzero(kind == Kind.FLUID)[0])
    hi = np.asarray(sim.solver.pset.domain_hi, float)
    x[i, 1] = hi[1] - 0.01 * sim.scene.dx
    v[i] = (0.0, 2.0, 0.0)
    st.x.assign(x)
    st.v.assign(v)
    return float(st.mass.numpy()[i])


def test_fluid_leaving_an_open_domain_is_outflow():
    """With open boundaries the domain is open: a splash past the box is removed and counted as outflow (the mass
    balance holds to round-off, the run says so), not a blow-up."""
    scene = scenes.load("channel_2d", resolution=10)
    sim = ws.Simulation(scene, device="cpu", quiet=True, check_every=5)
    s0 = sim.snapshot()
    f0 = s0["kind"] == Kind.FLUID
    M0 = float(s0["mass"][f0].astype(np.float64).sum())
    m_i = _fling_one_past_the_top(sim)
    sim.run(t_end=0.05, output_every=0.05)
    s = sim.snapshot()
    f = s["kind"] == Kind.FLUID
    assert float(s["x"][f][:, 1].max()) < float(sim.solver.pset.domain_hi[1])
    tot = sim.ob_totals
    assert tot["mass_out_total"] >= m_i
    M = float(s["mass"][f].astype(np.float64).sum())
    assert abs(M - M0 - (tot["mass_in_total"] - tot["mass_out_total"] + tot["mass_back_total"])) < 1e-6 * M0
    assert any("past the domain box removed as outflow" in n for n in sim.notes), sim.notes


def test_fluid_leaving_a_closed_domain_is_a_blow_up():
    scene = scenes.load("hydrostatic_2d", resolution=10)
    sim = ws.Simulation(scene, device="cpu", quiet=True, check_every=5)
    st = sim.solver.state
    x, v, kind = st.x.numpy(), st.v.numpy(), st.kind.numpy()[:st.n]
    i = int(np.flatnonzero(kind == Kind.FLUID)[-1])
    x[i, 1] = float(sim.solver.pset.domain_hi[1]) - 0.01 * scene.dx
    v[i] = (0.0, 2.0, 0.0)
    st.x.assign(x)
    st.v.assign(v)
    with pytest.raises(ws.SimulationBlowUp, match="left the domain"):
        sim.run(t_end=0.05, output_every=0.05)


def test_davinci_jet_two_phase_mass_balance_per_phase():
    """Each phase's mass follows its own inflow and outflow through the open boundaries (the per-phase sums of the
    conversions) to round-off: |imbalance| < 1e-6 of the fluid mass per phase."""
    scene = scenes.load("davinci_jet", resolution=4, phases=2)
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    sim.run(t_end=0.06, output_every=0.02)
    hist = sim.metrics_history
    assert len(hist) >= 3
    for m in hist:
        assert len(m["mass_imbalance_by_phase"]) == 2
        assert max(abs(v) for v in m["mass_imbalance_by_phase"]) < 1e-6, m["mass_imbalance_by_phase"]
    tot = sim.ob_totals
    assert tot["mass_in_by_phase"][1] > 0  # air came in through the inlet
    assert sum(tot["mass_in_by_phase"]) == pytest.approx(tot["mass_in_total"], rel=1e-9)
