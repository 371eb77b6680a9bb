"""The Da Vinci jet's time-series measures (scenes/jet_metrics.py, davinci_jet metrics) on synthetic snapshot dicts
whose answers are known by construction (no solver): exact to float64 round-off, so the tolerance is 1e-12
relative."""
import json

import numpy as np
import pytest

from warp_sph.scenes import davinci_jet
from warp_sph.scenes import jet_metrics as jm


def pool_snapshot(scene, t=0.0, extra_mass=0.0, m_in=0.0, m_out=0.0):
    """A synthetic davinci_jet snapshot (resolution 4: pool [0, 4] x [0, 3.2] m, H_P = 1.0 m):
      100 water particles at rest in the pool (z = 0.5), obid -1
      10 'shear layer' particles at 2 m/s, |omega| = 50 1/s (> omega_ref ~ 10), Q = 300 1/s^2
      20 slow particles at 1 m/s, |omega| = 5 1/s, Q = 199 1/s^2 (just below the threshold)
      jet water (obid 0 = the inlet): 3 in the pool plan, lowest at z = 0.4 m, at rest; 1 above the pool at
      z = 1.5 m moving at 4 m/s (excluded from the pool's energy); 1 beyond the front outlet plane (x > L_x) at
      z = 0.05 (outside the plan: not the penetration)
      an inlet particle (kind 3) at z = 0 and a wall particle (kind 1) with Q = 1000: in no measure
    every fluid particle m = 1 kg, rho = 1000 kg/m^3 (V = 1e-3 m^3); extra_mass adds to the first particle."""
    xs, vs, om, Q, obid, kind = [], [], [], [], [], []

    def add(n, x, v, w, q, ob=-1, k=0):
        for i in range(n):
            xs.append([x[0] + 0.01 * i, x[1], x[2]])
            vs.append(v)
            om.append([0.0, w, 0.0])
            Q.append(q)
            obid.append(ob)
            kind.append(k)

    add(100, (2.0, 1.0, 0.5), (0, 0, 0), 0.0, 0.0)
    add(10, (1.0, 1.6, 0.7), (2.0, 0, 0), 50.0, 300.0)
    add(20, (1.5, 1.6, 0.8), (0, 0, -1.0), 5.0, 199.0)
    add(1, (0.8, 1.6, 0.4), (0, 0, 0), 0.0, 0.0, ob=0)
    add(2, (0.8, 1.6, 0.6), (0, 0, 0), 0.0, 0.0, ob=0)
    add(1, (0.3, 1.6, 1.5), (0, 0, -4.0), 0.0, 0.0, ob=0)
    add(1, (4.05, 1.6, 0.05), (0, 0, 0), 0.0, 0.0, ob=0)
    add(1, (-0.05, 1.6, 0.0), (1.5, 0, 0), 0.0, 0.0, ob=0, k=3)
    add(1, (1.0, 1.0, -0.05), (0, 0, 0), 0.0, 1000.0, k=1)
    n = len(xs)
    mass = np.ones(n, np.float32)
    mass[0] += extra_mass
    obs = [{"kind": ob.kind} for ob in scene._open]
    return {"time": t, "kind": np.array(kind, np.int32), "x": np.array(xs, np.float32),
            "v": np.array(vs, np.float32), "mass": mass, "rho": np.full(n, 1000.0), "phase": np.zeros(n, np.int32),
            "Q": np.array(Q, np.float32), "vorticity": np.array(om, np.float32), "obid": np.array(obid, np.int32),
            "open_boundaries": json.dumps(obs), "mass_in_total": m_in, "mass_out_total": m_out,
            "mass_back_total": 0.0}


def test_davinci_metrics_on_a_synthetic_pool():
    scene = davinci_jet.build(resolution=4)
    H_P = scene.info["H_P"]
    assert H_P == pytest.approx(1.0) and scene.info["omega_ref"] == pytest.approx(10.0, rel=1e-3)
    m = scene.metrics(pool_snapshot(scene))
    assert m["jet_lowest_z"] == pytest.approx(0.4, rel=1e-6)
    assert m["jet_penetration_depth"] == pytest.approx(H_P - 0.4, rel=1e-6)
    # pool energy: 10 x 1/2 1 2^2 + 20 x 1/2 1 1^2 = 30 J, of which 20 J in the shear layers
    assert m["pool_kinetic_energy"] == pytest.approx(30.0, rel=1e-12)
    assert m["ke_fraction_shear_layers"] == pytest.approx(2.0 / 3.0, rel=1e-12)
    # Q > 200: the 10 shear-layer particles, 1e-3 m^3 each (the wall's Q = 1000 does not count)
    assert m["q_volume"] == pytest.approx(0.01, rel=1e-6)
    assert m["mass_imbalance"] == 0.0 and m["mass_imbalance_since"] == 0.0
    # later: 7 kg in, 2 kg out, the fluid 5 kg heavier: balanced; then 1% of m(0) too much
    m0 = m["fluid_mass"]
    m = scene.metrics(pool_snapshot(scene, t=1.0, extra_mass=5.0, m_in=7.0, m_out=2.0))
    assert abs(m["mass_imbalance"]) < 1e-6  # float32 masses
    m = scene.metrics(pool_snapshot(scene, t=2.0, extra_mass=5.0 + 0.01 * m0, m_in=7.0, m_out=2.0))
    assert m["mass_imbalance"] == pytest.approx(0.01, rel=1e-4)


def test_restart_measures_the_imbalance_from_its_first_output():
    scene = davinci_jet.build(resolution=4)
    m = scene.metrics(pool_snapshot(scene, t=3.0, extra_mass=5.0, m_in=7.0, m_out=2.0))
    assert m["mass_imbalance"] == 0.0 and m["mass_imbalance_since"] == 3.0


def test_jet_metric_functions():
    assert jm.penetration_depth(np.array([0.3, 0.2]), 1.0) == pytest.approx(0.8)
    assert np.isnan(jm.penetration_depth(np.zeros(0), 1.0))
    assert np.isnan(jm.ke_fraction(np.ones(2), np.zeros((2, 3)), np.ones(2), 0.5))
    assert jm.q_volume([2.0, 1.0], [1000.0, 500.0], [201.0, 201.0]) == pytest.approx(4e-3)
    assert jm.mass_imbalance(10.5, 10.0, 1.0, 0.5) == 0.0
    snap = {"kind": np.zeros(3, np.int32), "phase": np.array([0, 0, 1]), "obid": np.array([2, 0, 2])}
    assert jm.inlet_indices({"open_boundaries": '[{"kind": "outlet"}, {"kind": "x"}, {"kind": "inlet"}]'}) == [2]
    assert list(jm.jet_water(snap, [2])) == [True, False, False]  # the air particle is not jet water
    assert not jm.jet_water({"kind": np.zeros(2), "phase": np.zeros(2)}, [0]).any()  # no obid: no open boundary


def test_davinci_metrics_in_a_short_run():
    # a real run (resolution 4, a 3 x 2.5 H_J pool, 0.2 s, ~15 s on the CPU): the jet has left the inlet but not
    # reached the pool.  Its lowest water is the section's bottom row, z0 + dx/2 = H_P + 0.7 - 0.2 + 0.05 m, fallen
    # at most freely since it crossed the plane: z0 - g t^2 / 2 <= lowest <= z0 + dx.  The fluid mass is the sum of
    # the same float32 masses plus the inflow, so the imbalance is float round-off (< 1e-6).
    import warp_sph as ws
    from warp_sph import scenes

    scene = scenes.load("davinci_jet", resolution=4, pool_length=3.0, pool_width=2.5)
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    sim.run(t_end=0.2, output_every=0.1)
    first, last = sim.metrics_history[0], sim.metrics_history[-1]
    assert np.isnan(first["jet_lowest_z"]) and first["mass_imbalance"] == 0.0
    H_P, dx, t = scene.info["H_P"], 0.1, last["time"]
    z0 = H_P + 0.7 - 0.2
    print(f"short davinci run: t = {t:.3g} s, lowest jet water z = {last['jet_lowest_z']:.4g} m "
          f"(bounds {z0 - 0.5 * 9.81 * t * t:.4g}, {z0 + dx:.4g}), mass in {last['mass_in_total']:.4g} kg, "
          f"imbalance {last['mass_imbalance']:.3g}")
    assert last["mass_in_total"] > 0
    assert z0 - 0.5 * 9.81 * t * t <= last["jet_lowest_z"] <= z0 + dx
    assert last["jet_penetration_depth"] == pytest.approx(H_P - last["jet_lowest_z"], abs=1e-9)
    assert abs(last["mass_imbalance"]) < 1e-6
    assert last["ke_fraction_shear_layers"] < 0.5 and last["q_volume"] >= 0.0
