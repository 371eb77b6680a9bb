"""Stability suite: tensile instability.

Each test runs the weak variant (plain p_i + p_j pressure sum, no particle shifting) and the protected one (tensile
switch of eq. 5 + Sun 2019 PST) on the same scene, and asserts that the weak one forms clumps/voids by a measured
metric while the protected one does not.  The CI versions use the classical delta-SPH density diffusion for both
variants (chosen when the LES delta-term, before the nu^delta cap, limited the time step ~20x lower on these flows:
docs/decisions/001-nu-delta-cap.md); the `slow` versions run the full delta-LES-SPH defaults.

Metrics: minimum nearest-neighbour distance / dx (clumps: pairs collapsing onto each other) and the minimum of the
kernel-normalisation eigenvalue lambda in the interior (voids: lambda well below 1 away from the free surface).
"""
import numpy as np
import pytest

import warp_sph as ws
from warp_sph import Kind, scenes
from warp_sph import validation as V

WEAK = {"tensile_switch": False, "shifting": "none"}


def _fmt(m):
    return ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in m.items())


# ------------------------------------------------------------------- rotating patch (docs/validation.md#rotating-patch)
def _patch(device, res, t_end, weak, diffusion):
    model = {"density_diffusion": diffusion}
    r = V.rotating_patch(device, quick=True, resolution=res, t_end=t_end, plain=weak, model=model)
    m = r["metrics"]
    return {"nn": m["interior_min_nn_distance"], "lam": m["interior_lambda_min"], "blow_up": m["blow_up"],
            "Lz": m["Lz_ratio"]}


def test_rotating_patch_tensile(device):
    """30^2 patch to t omega = 3 (measured on the CPU: weak nn 0.50 dx, lambda 0.82; protected 0.74 dx, 0.96)."""
    weak = _patch(device, 30, 3.0, True, "classical")
    prot = _patch(device, 30, 3.0, False, "classical")
    msg = f"weak: {_fmt(weak)} | protected: {_fmt(prot)}"
    assert prot["blow_up"] is None, msg
    assert prot["nn"] > 0.65 and prot["lam"] > 0.93, "protected configuration clumped / opened voids: " + msg
    assert weak["nn"] < 0.6 or weak["lam"] < 0.88 or weak["blow_up"], "weak variant was not caught: " + msg
    assert weak["lam"] < prot["lam"] - 0.05, msg


@pytest.mark.slow
def test_rotating_patch_tensile_les(device):
    """delta-LES-SPH defaults, 30^2 to t omega = 2 (CPU: weak nn 0.027 dx, lambda 0.56; protected 0.73 dx, 0.96)."""
    weak = _patch(device, 30, 2.0, True, "les")
    prot = _patch(device, 30, 2.0, False, "les")
    msg = f"weak: {_fmt(weak)} | protected: {_fmt(prot)}"
    assert prot["blow_up"] is None and prot["nn"] > 0.65 and prot["lam"] > 0.93, msg
    assert weak["nn"] < 0.3 or weak["lam"] < 0.8 or weak["blow_up"], msg


# ---------------------------------------------------------------------------------------------- Taylor-Green, Re 1000
def periodic_nn_distance(x, period):
    """Nearest-neighbour distance in a periodic box (minimum image; brute force, fine to a few thousand points)."""
    x = np.asarray(x, np.float64)
    d = x[:, None, :] - x[None, :, :]
    for k, L in enumerate(np.asarray(period, np.float64)[: x.shape[1]]):
        if L > 0:
            d[..., k] -= np.round(d[..., k] / L) * L
    r = np.sqrt(np.sum(d * d, axis=2))
    np.fill_diagonal(r, np.inf)
    return r.min(axis=1)


def _taylor_green(device, res, Re, times, weak, diffusion, C_S=0.0):
    over = dict(WEAK) if weak else {}
    over.update(density_diffusion=diffusion, C_S=C_S)
    sim = ws.Simulation(scenes.load("taylor_green_2d", resolution=res, model=over, Re=Re), device=device,
                        quiet=True)
    nn_min, lam_min, blew = np.inf, np.inf, None
    try:
        for t in times:
            sim.run(t_end=t)
            s = sim.snapshot()
            f = s["kind"] == Kind.FLUID
            nn_min = min(nn_min, float(periodic_nn_distance(s["x"][f], s["period"]).min() / s["dx"]))
            lam_min = min(lam_min, float(s["lambda"][f].min()))
    except ws.SimulationBlowUp as e:
        blew = str(e).splitlines()[0]
    return {"nn": nn_min, "lam": lam_min, "blow_up": blew, "steps": sim.step_count}


def test_taylor_green_high_re_tensile(device):
    """24^2, Re = 1000 (p < 0 in the vortex cores), to t = 1 U/L (CPU: weak nn 0.21 dx, lambda 0.59;
    protected 0.50 dx, 0.89)."""
    times = (0.25, 0.5, 1.0)
    weak = _taylor_green(device, 24, 1000.0, times, True, "classical")
    prot = _taylor_green(device, 24, 1000.0, times, False, "classical")
    msg = f"weak: {_fmt(weak)} | protected: {_fmt(prot)}"
    assert prot["blow_up"] is None, msg
    assert prot["nn"] > 0.45 and prot["lam"] > 0.85, "protected configuration clumped / opened voids: " + msg
    assert weak["nn"] < 0.35 and weak["lam"] < 0.75, "weak variant was not caught: " + msg


@pytest.mark.slow
def test_taylor_green_high_re_tensile_les(device):
    """The same with the delta-LES-SPH defaults (LES delta-term, Smagorinsky C_S = 0.18), 32^2 to t = 1 (CPU: weak
    nn 0.37 dx at t = 0.5, protected 0.63 dx)."""
    times = (0.5, 1.0)
    C_S = ws.Model().C_S
    weak = _taylor_green(device, 32, 1000.0, times, True, "les", C_S)
    prot = _taylor_green(device, 32, 1000.0, times, False, "les", C_S)
    msg = f"weak: {_fmt(weak)} | protected: {_fmt(prot)}"
    assert prot["blow_up"] is None and prot["nn"] > 0.55, msg
    assert weak["nn"] < 0.45 or weak["blow_up"], msg
