"""Stability suite: long-time drift of the hydrostatic tank.

warp_sph.validation.hydrostatic measures the bottom pressure (mean of the last 10 time units) against rho g H, the
linearity of p(z), the kinetic energy after the transient, the free-surface drift / dx (mean height of the top layer
away from the side walls, end against start) and the particles through the walls.

Weak variant: the Molteni & Colagrossi 2009 delta-term, delta h c0 with psi_ji = 2 (rho_j - rho_i) r_ji / |r_ji|^2
(Model.density_diffusion = "molteni"): psi does not vanish for the hydrostatic density gradient, so the term diffuses
the stratification away - the bottom pressure falls, the column loses its equilibrium, particles go through the
bottom wall.  Protected: the delta-LES-SPH term of eq. (3), with the renormalised psi (its gradient correction makes
psi vanish for a linear density field) and nu^delta ~ ||D||.  The classical delta-SPH term (Antuono 2012: delta h c0,
renormalised psi) is reported in the slow test.
"""
import pytest

from warp_sph import validation as V


def _summary(r):
    s = "; ".join(f"{c['check']} = {c['value']:.4g} ({'ok' if c['ok'] else 'FAIL'})" for c in r["checks"])
    return s + (f"; blow-up: {r['metrics']['blow_up']}" if r["metrics"].get("blow_up") else "")


def test_hydrostatic_drift_short(device):
    """H/dx = 12 to t sqrt(g/H) = 10 (CPU: bottom p "molteni" 0.932 rho g H, "les" 1.0095 - the coarse-resolution
    wall bias; at H/dx = 16 "molteni" reads 0.974 at t sqrt(g/H) = 5 and blows up through the bottom wall at 18)."""
    prot = V.hydrostatic(device, resolution=12, t_nondim=10.0, model={"density_diffusion": "les"})
    weak = V.hydrostatic(device, resolution=12, t_nondim=10.0, model={"density_diffusion": "molteni"})
    pw, pp = weak["metrics"]["bottom_pressure_ratio"], prot["metrics"]["bottom_pressure_ratio"]
    msg = f"les: {_summary(prot)} | molteni: {_summary(weak)}"
    assert prot["metrics"].get("blow_up") is None, msg
    assert abs(pp - 1.0) < 0.015 and prot["metrics"]["penetrations"] == 0, "the delta-LES-SPH tank drifted: " + msg
    assert weak["metrics"].get("blow_up") or (abs(pw - 1.0) > 0.04 and abs(pw - 1.0) > 3.0 * abs(pp - 1.0)), (
        "the Molteni tank was not caught: " + msg)


@pytest.mark.slow
def test_hydrostatic_long_time_drift(device):
    """t sqrt(g/H) = 200 at H/dx = 16: the delta-LES-SPH tank passes every check of validation.hydrostatic, the
    Molteni one fails them.  Measured on the CPU: "les" bottom p error 0.0091, E_k 2.8e-6 MgH, surface drift
    0.024 dx, no penetration; "molteni" blows up at t sqrt(g/H) = 18 (particles through the bottom wall).  The
    classical delta-SPH term (renormalised psi) passes too at this size (p error 0.0065, drift 0.13 dx: 5.7x the LES
    drift, within the 0.5 dx tolerance), so it is not the weak variant here."""
    prot = V.hydrostatic(device, resolution=16, t_nondim=200.0, model={"density_diffusion": "les"})
    weak = V.hydrostatic(device, resolution=16, t_nondim=200.0, model={"density_diffusion": "molteni"})
    msg = f"les: {_summary(prot)} | molteni: {_summary(weak)}"
    assert prot["passed"], "the delta-LES-SPH tank drifted: " + msg
    assert not weak["passed"], "the Molteni tank was not caught: " + msg
