"""Rayleigh-Taylor linear-test set-up: with conform=True the lattice is moved by the mode's
divergence-free potential-flow displacement, so the interface follows eta(x) = L - a0 cos(kx) to within the
displacement's decay over half a row, a0 (1 - exp(-k dx/2)), instead of a staircase of whole rows (error up to dx/2);
the displacement is divergence-free (areas kept; pairs shortened at most by its strain k a0).  The staircase set-up must fail the interface check."""
import numpy as np
import pytest

from warp_sph import Kind, scenes


def _interface_error_and_spacing(conform, res=20, a0=0.02):
    ps = scenes.load("rayleigh_taylor_2d", resolution=res, a0=a0, mode="cos", seed_velocity=True,
                        conform=conform, walls="free-slip").build()
    f = ps.kind == Kind.FLUID
    x, ph, dx, k = ps.x[f, :2], ps.phase[f], ps.dx, 2.0 * np.pi
    col = np.round((x[:, 0] - 0.5 * dx) / dx).astype(int)
    err = []
    for c in np.unique(col):
        heavy, light = (col == c) & (ph == 0), (col == c) & (ph == 1)
        xc = x[heavy][np.argmin(x[heavy, 1]), 0]
        mid = 0.5 * (x[heavy, 1].min() + x[light, 1].max())  # between the lowest heavy and the highest light row
        err.append(abs(mid - (1.0 - a0 * np.cos(k * xc))))
    d2 = ((x[:, None, :] - x[None, :, :]) ** 2).sum(-1)
    np.fill_diagonal(d2, np.inf)
    return max(err) / dx, float(np.sqrt(d2.min())) / dx


def test_conforming_interface_follows_the_mode_and_keeps_the_spacing():
    err, spacing = _interface_error_and_spacing(True)
    bound = 0.02 * (1.0 - np.exp(-2.0 * np.pi * 0.05 / 2)) / 0.05  # a0 (1 - exp(-k dx/2)) / dx = 0.058
    assert err < 1.1 * bound, err
    # divergence-free, so areas are kept; the strain of the displacement, k a0 = 0.13, shortens some pairs
    assert spacing > 1.0 - 1.2 * 2.0 * np.pi * 0.02, spacing


def test_staircase_interface_misses_the_mode():
    err, spacing = _interface_error_and_spacing(False)
    assert err > 0.3, err  # whole rows: up to dx/2 off the mode
    assert spacing == pytest.approx(1.0, abs=1e-5)
