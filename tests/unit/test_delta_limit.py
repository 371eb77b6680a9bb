"""The delta-diffusion time-step limit in a shear field of known ||D|| (docs/decisions/001-nu-delta-cap.md).

The Taylor-Green field u = U (sin kx cos ky, -cos kx sin ky), k = 2 pi / L, has D_xy = 0 and
||D|| = sqrt(2 D:D) = 2 k U |cos kx cos ky|, so max ||D|| = 4 pi U / L.  With the seed's printed reading
(nu^delta = (C_delta R)^2 ||D||, C_delta = 6, R = 2h) the limit dt_delta = cfl_delta h^2 / max nu^delta is
cfl_delta / (144 max ||D||) whatever the resolution, far below the acoustic h / (c0 + U); with the cap
nu^delta <= delta_cap h c0 it is cfl_delta h / (delta_cap c0) >= the acoustic limit.
"""
import math

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import Kind, scenes

N = 20  # particles per side: h = 2 dx = 0.1, R = 0.2 (L = 1)
U, C0 = 1.0, 10.0  # taylor_green_2d: U = 1, c0 = U / 0.1
ND_EXACT = 4.0 * math.pi * U


def one_step(device, **model):
    scene = scenes.load("taylor_green_2d", resolution=N, model=dict(density_diffusion="les", **model))
    sim = ws.Simulation(scene, device=device, quiet=True, check_every=1)
    sim.advance(1)
    lim = sim.dt_limits()
    snap = sim.snapshot()
    nd = float(np.max(snap["norm_D"][snap["kind"] == Kind.FLUID]))
    return sim, lim, nd


def test_old_reading_delta_limit_binds_far_below_acoustic(device):
    """Seed's printed constants, no cap: dt_delta = cfl_delta h^2 / ((6 R)^2 max||D||) << acoustic."""
    sim, lim, nd = one_step(device, delta_cap=None, delta_length_dx=None)
    m = sim.model
    h = sim.pset.h
    R = 2.0 * h
    # the discrete ||D|| of the lattice field: 4 pi U within 15% (the lattice samples |cos kx cos ky| <= 0.975 at
    # 20 per side and the kernel sum attenuates a sine at k h = 0.63 by ~10%; measured 0.873 of 4 pi U)
    assert nd == pytest.approx(ND_EXACT, rel=0.15)
    assert lim["density-diffusion"] == pytest.approx(m.cfl_delta * h * h / ((m.C_delta * R) ** 2 * nd), rel=0.05)
    assert lim["density-diffusion"] < m.cfl_delta * h * h / ((m.C_delta * R) ** 2 * 0.85 * ND_EXACT)
    assert lim["acoustic"] == pytest.approx(m.cfl_acoustic * h / (C0 + U), rel=0.02)
    # ~60x below: the collapse of the printed reading (docs/decisions/001-nu-delta-cap.md)
    assert lim["density-diffusion"] < 0.1 * lim["acoustic"]


def test_default_reading_delta_limit_does_not_bind(device):
    """Default reading (delta_cap): nu^delta <= delta_cap h c0, so dt_delta = cfl_delta h/(delta_cap c0) > acoustic."""
    sim, lim, nd = one_step(device)
    m = sim.model
    assert m.delta_cap is not None
    h = sim.pset.h
    assert nd == pytest.approx(ND_EXACT, rel=0.15)
    # the shear is strong enough that the cap is active: (C_delta R)^2 max||D|| > delta_cap h c0
    assert (m.C_delta * 2.0 * h) ** 2 * nd > m.delta_cap * h * C0
    assert lim["density-diffusion"] == pytest.approx(m.cfl_delta * h / (m.delta_cap * C0), rel=1e-5)
    assert lim["density-diffusion"] > lim["acoustic"]
    assert min(lim.values()) == lim["acoustic"]


def test_delta_length_reading(device):
    """delta_length_dx = 1: l_delta = dx in nu^delta, so nu^delta is (R/dx)^2 = 16 times smaller in 2D."""
    sim, lim, nd = one_step(device, delta_cap=None, delta_length_dx=1.0)
    m = sim.model
    h, dx = sim.pset.h, sim.pset.dx
    assert lim["density-diffusion"] == pytest.approx(m.cfl_delta * h * h / ((m.C_delta * dx) ** 2 * nd), rel=0.05)


@pytest.mark.parametrize("name,value", [("delta_cap", 0.0), ("delta_cap", -0.1), ("delta_cap", float("nan")),
                                        ("delta_length_dx", 0.0), ("delta_length_dx", "1")])
def test_bad_delta_reading_is_a_config_error(name, value):
    with pytest.raises(ws.ConfigError, match=name):
        ws.Model(**{name: value})
