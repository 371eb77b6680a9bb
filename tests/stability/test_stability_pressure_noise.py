"""Stability suite: pressure noise without density diffusion.

Weakly-compressible SPH without a diffusive term in the continuity equation carries a spurious high-frequency
(particle-to-particle) pressure field.  The measure is the rms of p_i - <p>_i over the fully supported fluid
particles (farther than one support radius 2h from walls and from the free surface), where <p>_i is the
Wendland-weighted local mean (warp_sph.analysis.pressure_noise): the smooth part of the field, hydrostatic p(z)
included, cancels, the noise does not.  Normalised by rho0 g H.  Each test runs density_diffusion="none" (weak)
against the delta-LES-SPH default "les" (protected) and asserts the weak one noisy and the protected one damped.
"""
import math

import numpy as np

import warp_sph as ws
from warp_sph import Kind, scenes
from warp_sph.analysis import distance_to_set, pressure_noise


def interior_pressure_noise(snap, H, g):
    f = snap["kind"] == Kind.FLUID
    x, h = snap["x"], snap["h"]
    far = distance_to_set(x, x[~f]) > 2.0 * h  # away from the walls
    surface = f & (snap["lambda"] < 0.9)
    far &= distance_to_set(x, x[surface]) > 2.0 * h  # and from the free surface
    sel = (f & far)[f]
    assert np.count_nonzero(sel) >= 20, "too few fully supported particles for the noise measure"
    r = pressure_noise(x[f], snap["p"][f], h, sel)
    return float(np.sqrt(np.mean(r * r)) / (snap_rho0(snap) * g * H))


def snap_rho0(snap):
    return 1000.0  # all scenes here are water (Model.rho0 default)


def _run(scene, device, times):
    sim = ws.Simulation(scene, device=device, quiet=True)
    out, blew = [], None
    try:
        for t in times:
            sim.run(t_end=t)
            out.append(interior_pressure_noise(sim.snapshot(), scene.info.get("H", 2 * scene.info.get("a", 0.0)),
                                               scene.info["g"]))
    except ws.SimulationBlowUp as e:
        blew = str(e).splitlines()[0]
    return {"noise": out, "blow_up": blew, "steps": sim.step_count}


def test_hydrostatic_pressure_noise(device):
    """Tank H/dx = 16 to t sqrt(g/H) = 5 (CPU: max noise "none" 7.1e-3 rho g H, "les" 1.3e-3, "classical" 3.6e-4)."""
    tu = math.sqrt(1.0 / 9.81)
    times = [k * tu for k in (1.0, 2.0, 5.0)]
    res = {}
    for dd in ("none", "les"):
        res[dd] = _run(scenes.load("hydrostatic_2d", resolution=16, model={"density_diffusion": dd}), device, times)
    weak, prot = max(res["none"]["noise"], default=np.inf), max(res["les"]["noise"], default=np.inf)
    msg = f"max noise / (rho g H): none {weak:.3g}, les {prot:.3g}; runs {res}"
    assert res["les"]["blow_up"] is None and prot < 2.0e-3, "protected run noisy: " + msg
    assert weak > 2.5e-3 or res["none"]["blow_up"], "weak run not caught: " + msg
    assert weak > 2.0 * prot, msg


def test_dam_break_pressure_noise(device):
    """Dam break H/dx = 24 to T = t sqrt(2g/a) = 1 (CPU: noise "none" 2.1e-2 at T = 0.5, 6.9e-2 at T = 1 and a
    blow-up at T = 1.5; "les" 1.7e-3, 8.3e-4)."""
    scene = scenes.load("dam_break_2d", resolution=24, model={"density_diffusion": "les"})
    ts = scene.info["T_scale"]
    times = [0.5 / ts, 1.0 / ts]
    prot = _run(scene, device, times)
    weak = _run(scenes.load("dam_break_2d", resolution=24, model={"density_diffusion": "none"}), device, times)
    msg = f"weak (none): {weak} | protected (les): {prot}"
    assert prot["blow_up"] is None and max(prot["noise"]) < 5.0e-3, "protected run noisy: " + msg
    assert weak["blow_up"] or max(weak["noise"]) > 1.0e-2, "weak run not caught: " + msg
    assert weak["blow_up"] or max(weak["noise"]) > 5.0 * max(prot["noise"]), msg
