"""Subgrid models of mu^T (Model.sgs_model): Nicoud et al. 2011's sigma model against the exact singular-value
formula, its zeros (2D flows, pure shear, solid rotation, axisymmetric strain), and a laminar flow the particles
resolve: the 2D Taylor-Green vortex at Re = 100 on 64^2 particles decays as the analytic solution with the sigma
model (within 3% at t = 1), while Smagorinsky's ||D|| closure makes it decay too fast (measured -5.9%)."""
import numpy as np
import pytest
import warp as wp

import warp_sph as ws
from warp_sph import validation as V
from warp_sph.kernels.terms import sigma_model_rate, strain_rate_norm

# forward-only kernels, as the package's own (a module option; wp.config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.kernel
def _rates(G: wp.array(dtype=wp.mat33), sigma: wp.array(dtype=float), norm_D: wp.array(dtype=float)):
    i = wp.tid()
    sigma[i] = sigma_model_rate(G[i])
    norm_D[i] = strain_rate_norm(G[i])


def _eval(mats):
    G = wp.array(np.asarray(mats, np.float32), dtype=wp.mat33, device="cpu")
    s = wp.zeros(len(mats), dtype=float, device="cpu")
    d = wp.zeros(len(mats), dtype=float, device="cpu")
    wp.launch(_rates, len(mats), [G, s, d], device="cpu")
    return s.numpy(), d.numpy()


def _exact_sigma_rate(G):
    s1, s2, s3 = np.linalg.svd(np.asarray(G, np.float64), compute_uv=False)
    return s3 * (s1 - s2) * (s2 - s3) / s1**2


def test_sigma_model_vanishes_where_nicoud_says():
    mats = {
        "pure shear": [[0, 1, 0], [0, 0, 0], [0, 0, 0]],
        "2D solid rotation": [[0, -1, 0], [1, 0, 0], [0, 0, 0]],
        "2D strain": [[1, 0, 0], [0, -1, 0], [0, 0, 0]],
        "2D Taylor-Green gradient": [[0.3, -0.7, 0], [0.2, -0.3, 0], [0, 0, 0]],
        "3D solid rotation": [[0, -1, 2], [1, 0, -1], [-2, 1, 0]],
        "axisymmetric strain": [[1, 0, 0], [0, -0.5, 0], [0, 0, -0.5]],
    }
    sigma, norm_D = _eval(list(mats.values()))
    for name, s, d in zip(mats, sigma, norm_D, strict=True):
        assert abs(s) < 1e-6, f"{name}: D_sigma = {s}"
        if name not in ("2D solid rotation", "3D solid rotation"):
            assert d > 0.5, f"{name}: Smagorinsky's ||D|| = {d} does not vanish (the contrast this model is for)"


def test_sigma_model_equals_the_singular_value_formula():
    rng = np.random.default_rng(3)
    mats = [rng.normal(size=(3, 3)) for _ in range(50)]
    mats += [np.diag([1.0, 0.2, -1.2])]  # s = 1.2, 1, 0.2: D_sigma = 0.2 * 0.2 * 0.8 / 1.44
    sigma, _ = _eval(mats)
    exact = np.array([_exact_sigma_rate(G) for G in mats])
    np.testing.assert_allclose(sigma, exact, rtol=2e-4, atol=2e-6)  # float32 SVD of O(1) entries
    assert abs(sigma[-1] - 0.2 * 0.2 * 0.8 / 1.44) < 1e-6


def test_model_refuses_an_unknown_sgs_model():
    with pytest.raises(ws.ConfigError, match="sgs_model"):
        ws.Model(sgs_model="vreman")
    with pytest.raises(ws.ConfigError, match="C_sigma"):
        ws.Model(sgs_model="sigma", C_sigma=-1.0)
    assert ws.Model(sgs_model="sigma").sgs_constant() == 1.5 and ws.Model().sgs_constant() == 0.0
    assert ws.Model(C_S=0.18).sgs_constant() == 0.18


@pytest.mark.parametrize("Re", [100.0, 1000.0])
def test_taylor_green_64_decays_as_the_analytic_vortex_with_the_defaults(Re):
    """The product defaults (no mu^T, decision 020) within 3% of exp(-8 pi^2 t / Re) at t = 1 on 64^2 particles; the
    paper's Smagorinsky term misses by 5.9% at Re = 100 (docs/validation.md#laminar-closure)."""
    r = V.taylor_green(device="cpu", resolution=64, les=True, Re=Re)
    err = r["metrics"]["decay_error"]
    assert abs(err) < 0.03, f"decay error {err:+.4f} at t = 1, Re = {Re:g}"


def test_taylor_green_64_decays_as_the_analytic_vortex_with_the_sigma_model():
    # the defaults otherwise (LES delta term, l = R): mu^T from the sigma model at C_sigma = 1.5
    r = V.taylor_green(device="cpu", resolution=64, model={"sgs_model": "sigma"}, les=True)
    err = r["metrics"]["decay_error"]
    assert abs(err) < 0.03, f"decay error {err:+.4f} at t = 1 with the sigma model"
