"""warp_sph.analysis.mls_probe: first-order MLS sampling of a particle field, exact for linear fields even where the
kernel support is cut by a wall (where a Shepard mean is biased by the particles' centroid offset)."""
import numpy as np

from warp_sph.analysis import mls_probe, wendland_c2_weight


def _lattice(n, dx):
    g = (np.arange(n) + 0.5) * dx
    X, Y = np.meshgrid(g, g, indexing="ij")
    return np.stack([X.ravel(), Y.ravel()], axis=1)


def test_linear_field_is_exact_at_a_cut_support():
    dx, h = 0.02, 0.026
    x = _lattice(50, dx)
    f = 3.0 + 2.0 * x[:, 0] - 5.0 * x[:, 1]
    probes = np.array([[0.5, 0.5], [0.5, 0.99], [0.013, 0.42], [0.997, 0.003]])  # interior, by walls, a corner
    got = mls_probe(x, f, probes, h)
    exact = 3.0 + 2.0 * probes[:, 0] - 5.0 * probes[:, 1]
    assert np.max(np.abs(got - exact)) < 1e-9
    # the plain Shepard mean at the wall probe is off by the gradient times the centroid offset (~0.03 here)
    r = np.linalg.norm(x - probes[1], axis=1)
    w = wendland_c2_weight(r, h)
    assert abs(w @ f / w.sum() - exact[1]) > 0.01


def test_vector_field_and_quadratic_error_order():
    p = np.array([[0.31, 0.47], [0.5, 0.95]])
    errs = []
    for n in (30, 60):
        x = _lattice(n, 1.0 / n)
        f = np.stack([np.sin(np.pi * x[:, 0]), x[:, 1] ** 2], axis=1)
        got = mls_probe(x, f, p, 1.3 / n)
        ex = np.stack([np.sin(np.pi * p[:, 0]), p[:, 1] ** 2], axis=1)
        errs.append(np.max(np.abs(got - ex)))
    assert got.shape == (2, 2)
    assert errs[1] < 0.35 * errs[0], f"second-order convergence expected, errors {errs}"


def test_empty_support_gives_nan():
    x = _lattice(10, 0.1)
    assert np.isnan(mls_probe(x, x[:, 0], np.array([[5.0, 5.0]]), 0.13))[0]
