"""Stability suite: interface fragmentation / inter-penetration in multiphase (docs/validation.md#stability,
seed: without the repulsion eq. (6) "a non-physical inter-penetration of particles" occurs).

An air bubble (bubble_rise_2d, R_b/dx = 4, density ratio 833) rises to t sqrt(g/R_b) = 1.5 with the defaults (the
impedance interface and the interface repulsion eps_chi = 0.05) and under the paper's sum without the repulsion
(interface_pressure "switch", eps_chi = 0).  Metrics from the scene: the number of
connected air regions (link length R) and the number of water particles inside the bubble (within r_eq/2 of the
air centroid).  Measured on the CPU (docs/validation.md#stability): eps 0 -> 8 water particles inside at 1.5,
eps 0.05 -> none, one air region at every output.  The R_b/dx = 6 version is the slow test in
tests/unit/test_multiphase.py.
"""
import warp_sph as ws
from warp_sph import scenes


def _bubble(device, eps, res=4, t_nondim=1.5, n_out=3, **model):
    scene = scenes.load("bubble_rise_2d", resolution=res, model={"interface_epsilon": eps, **model})
    tu = scene.info["time_unit"]
    sim = ws.Simulation(scene, device=device, quiet=True)
    hist = []
    for k in range(1, n_out + 1):
        sim.run(t_end=t_nondim * tu * k / n_out)
        hist.append(scene.metrics(sim.snapshot()))
    return hist


def test_interface_repulsion_prevents_inter_penetration(device):
    # the paper's sum over both phases without eq. (6) lets water in (the seed's observation); the default (the
    # impedance interface, decision 021, with eq. 6) keeps it out
    weak = _bubble(device, 0.0, interface_pressure="switch")
    protected = _bubble(device, 0.05)
    inside_weak = max(m["water_inside_bubble"] for m in weak)
    assert inside_weak >= 3, f"without the repulsion water should enter the bubble, got {inside_weak} particles"
    assert all(m["water_inside_bubble"] == 0 for m in protected), [m["water_inside_bubble"] for m in protected]
    assert all(m["air_components"] == 1 for m in protected), [m["air_components"] for m in protected]
