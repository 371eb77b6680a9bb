"""Unit tests of the SPH kernel functions (kernels/kernel_fn.py, shifting.py, terms.py, eos.py) on the Warp CPU
backend, plus the renormalisation matrix through the real solver path (warp_sph.solver.Solver.evaluate).

Every check compares with an analytic value and states its tolerance.  Where a tolerance is looser than the
float32 round-off it is because the quantity is a lattice sum whose quadrature error at the given h/dx is known
(the numbers are quoted next to each tolerance; they were measured in float64 and are properties of the Wendland C2
kernel on a square/cubic lattice, not of the code).
"""
import math

import numpy as np
import pytest
import warp as wp

from warp_sph import Kind

wp.init()

import warp_sph as ws  # noqa: E402
from warp_sph.kernels.eos import tait_density_perturbation, tait_pressure  # noqa: E402
from warp_sph.kernels.kernel_fn import (  # noqa: E402
    wendland_c2,
    wendland_c2_alpha,
    wendland_c2_grad,
    wendland_c2_value,
)
from warp_sph.kernels.shifting import guarded_inverse, min_eigenvalue_2d, min_eigenvalue_3d  # noqa: E402
from warp_sph.kernels.terms import (  # noqa: E402
    harmonic_mean,
    les_delta_coefficient,
    renormalisation_matrix_term,
    strain_rate_norm,
    tensile_switch_pressure,
    viscous_smagorinsky,
)

# forward-only kernels, as the package's own (a module option; wp.config is left alone)
wp.set_module_options({"enable_backward": False})

DEV = "cpu"


# ============================================================================ helpers
def lattice_offsets(dim, dx, radius, offset=0.0):
    """Points k dx (+ offset) of the regular lattice with |x| < radius (3-component, z = 0 in 2D), float64."""
    n = int(math.ceil(radius / dx)) + 2
    ax = (np.arange(-n, n + 1) + offset) * dx
    if dim == 2:
        X, Y = np.meshgrid(ax, ax, indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    else:
        X, Y, Z = np.meshgrid(ax, ax, ax, indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    return pts[np.linalg.norm(pts, axis=1) < radius]


def vec3_array(a):
    return wp.array(np.asarray(a, np.float32).reshape(-1, 3), dtype=wp.vec3, device=DEV)


def f32_array(a):
    return wp.array(np.asarray(a, np.float32).ravel(), dtype=float, device=DEV)


# ============================================================================ test kernels
@wp.kernel
def k_kernel_value(r: wp.array(dtype=float), h: float, alpha: float, out: wp.array(dtype=float)):
    i = wp.tid()
    out[i] = wendland_c2(r[i], h, alpha)


@wp.kernel
def k_kernel_grad(x_ji: wp.array(dtype=wp.vec3), h: float, alpha: float, out: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    x = x_ji[i]
    out[i] = wendland_c2_grad(x, wp.length(x), h, alpha)


@wp.kernel
def k_kernel_grad_fd(
    x_i: wp.array(dtype=wp.vec3), x_j: wp.array(dtype=wp.vec3), eps: float, h: float, alpha: float,
    out: wp.array(dtype=wp.vec3),
):
    # fourth-order central difference of W(|r_i - r_j|) with respect to r_i (grad_i W_ij)
    i = wp.tid()
    xi = x_i[i]
    xj = x_j[i]
    g = wp.vec3(0.0)
    for a in range(3):
        e = wp.vec3(0.0)
        e[a] = eps
        wp2 = wendland_c2(wp.length(xi + 2.0 * e - xj), h, alpha)
        wp1 = wendland_c2(wp.length(xi + e - xj), h, alpha)
        wm1 = wendland_c2(wp.length(xi - e - xj), h, alpha)
        wm2 = wendland_c2(wp.length(xi - 2.0 * e - xj), h, alpha)
        g[a] = (-wp2 + 8.0 * wp1 - 8.0 * wm1 + wm2) / (12.0 * eps)
    out[i] = g


@wp.kernel
def k_lattice_moment(
    offsets: wp.array(dtype=wp.vec3), n: int, h: float, alpha: float, V: float, out: wp.array(dtype=wp.mat33)
):
    # M = sum_j x_ji (x) grad_i W_ij V_j over a full lattice around i (one thread)
    M = wp.mat33(0.0)
    for k in range(n):
        x = offsets[k]
        r = wp.length(x)
        M += renormalisation_matrix_term(x, wendland_c2_grad(x, r, h, alpha), V)
    out[0] = M


@wp.kernel
def k_renormalised_gradient(
    x: wp.array(dtype=wp.vec3),
    V: wp.array(dtype=float),
    f: wp.array(dtype=float),
    n: int,
    h: float,
    alpha: float,
    grad_out: wp.array(dtype=wp.vec3),
    raw_out: wp.array(dtype=wp.vec3),
    lam_out: wp.array(dtype=float),
    L_out: wp.array(dtype=wp.mat33),
):
    # brute-force 2D: M_i = sum V_j x_ji (x) gW ; L_i = M_i^-1 (guarded) ; <grad f>_i = sum (f_j - f_i) L_i gW V_j
    i = wp.tid()
    xi = x[i]
    R = 2.0 * h
    M = wp.mat33(0.0)
    for j in range(n):
        x_ji = x[j] - xi
        r = wp.length(x_ji)
        if r < R and r > 1.0e-9 * h:
            M += renormalisation_matrix_term(x_ji, wendland_c2_grad(x_ji, r, h, alpha), V[j])
    M[2, 2] = 1.0  # 2D, as kernels/gradients.py does
    lam = min_eigenvalue_2d(M)
    L = guarded_inverse(M, lam, 1.0e-3, 0.1)
    g = wp.vec3(0.0)
    graw = wp.vec3(0.0)
    for j in range(n):
        x_ji = x[j] - xi
        r = wp.length(x_ji)
        if r < R and r > 1.0e-9 * h:
            gW = wendland_c2_grad(x_ji, r, h, alpha)
            g += (f[j] - f[i]) * (L * gW) * V[j]
            graw += (f[j] - f[i]) * gW * V[j]
    grad_out[i] = g
    raw_out[i] = graw
    lam_out[i] = lam
    L_out[i] = L


@wp.kernel
def k_eig_inverse(
    M: wp.array(dtype=wp.mat33), det_min: float, lam_min: float,
    lam2_out: wp.array(dtype=float), lam3_out: wp.array(dtype=float), L_out: wp.array(dtype=wp.mat33),
):
    i = wp.tid()
    m = M[i]
    lam2_out[i] = min_eigenvalue_2d(m)
    l3 = min_eigenvalue_3d(m)
    lam3_out[i] = l3
    L_out[i] = guarded_inverse(m, l3, det_min, lam_min)


@wp.kernel
def k_eos(
    p_in: wp.array(dtype=float), rhop_in: wp.array(dtype=float), rho0: float, c0: float, gamma: float,
    rhop_of_p: wp.array(dtype=float), p_of_rhop_of_p: wp.array(dtype=float), p_of_rhop: wp.array(dtype=float),
):
    i = wp.tid()
    rp = tait_density_perturbation(p_in[i], rho0, c0, gamma)
    rhop_of_p[i] = rp
    p_of_rhop_of_p[i] = tait_pressure(rp, rho0, c0, gamma)
    p_of_rhop[i] = tait_pressure(rhop_in[i], rho0, c0, gamma)


@wp.kernel
def k_pair_terms(
    a: wp.array(dtype=float), b: wp.array(dtype=float),
    switch_out: wp.array(dtype=float), delta_out: wp.array(dtype=float), hmean_out: wp.array(dtype=float),
):
    i = wp.tid()
    switch_out[i] = tensile_switch_pressure(a[i], b[i])
    delta_out[i] = les_delta_coefficient(a[i], b[i])
    hmean_out[i] = harmonic_mean(a[i], b[i])


@wp.kernel
def k_strain_norm(G: wp.array(dtype=wp.mat33), out: wp.array(dtype=float)):
    i = wp.tid()
    out[i] = strain_rate_norm(G[i])


@wp.func
def velocity_field(x: wp.vec3, mode: int, s: float):
    u = wp.vec3(0.0)
    if mode == 0:
        u = wp.vec3(s * x[1], 0.0, 0.0)  # linear shear
    elif mode == 1:
        u = wp.vec3(x[1] * x[1], 0.0, 0.0)  # div-free, Laplacian (2, 0)
    else:
        u = wp.vec3(x[0] * x[0], 0.0, 0.0)  # Laplacian (2, 0), grad div (2, 0)
    return u


@wp.kernel
def k_viscous_lattice(
    offsets: wp.array(dtype=wp.vec3), n: int, xi: wp.vec3, mode: int, s: float, K: float, mu: float, h: float,
    alpha: float, V: float, out: wp.array(dtype=wp.vec3),
):
    # F_i = sum_j K (mu_ij + 0) pi_ij grad_i W_ij V_j on a full lattice around xi (one thread)
    ui = velocity_field(xi, mode, s)
    F = wp.vec3(0.0)
    for k in range(n):
        x_ji = offsets[k]
        r2 = wp.dot(x_ji, x_ji)
        if r2 > 0.0:
            r = wp.sqrt(r2)
            uj = velocity_field(xi + x_ji, mode, s)
            gW = wendland_c2_grad(x_ji, r, h, alpha)
            F += viscous_smagorinsky(K, harmonic_mean(mu, mu), 0.0, uj - ui, x_ji, r2, gW, V)
    out[0] = F


# ============================================================================ 1. normalisation
@pytest.mark.parametrize("dim", [2, 3])
def test_alpha_matches_spec(dim):
    h = 0.37
    expected = 7.0 / (4.0 * math.pi * h * h) if dim == 2 else 21.0 / (16.0 * math.pi * h**3)
    assert wendland_c2_alpha(dim, h) == pytest.approx(expected, rel=1e-14)
    with pytest.raises(ValueError):
        wendland_c2_alpha(4, h)


@pytest.mark.parametrize("dim", [2, 3])
def test_kernel_continuous_normalisation(dim):
    """int W dV = 1: radial Simpson quadrature of the device W, tolerance 1e-5 (float32 values)."""
    h = 0.3
    alpha = wendland_c2_alpha(dim, h)
    r = np.linspace(0.0, 2.0 * h, 2001)
    out = wp.zeros(len(r), dtype=float, device=DEV)
    wp.launch(k_kernel_value, len(r), [f32_array(r), h, alpha, out], device=DEV)
    W = out.numpy().astype(np.float64)
    shell = 2.0 * math.pi * r if dim == 2 else 4.0 * math.pi * r * r
    y = W * shell
    dr = r[1] - r[0]
    integral = dr / 3.0 * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum() + 2.0 * y[2:-1:2].sum())
    assert abs(integral - 1.0) < 1e-5


# lattice quadrature error |sum W dx^n - 1| of the exact Wendland C2 (measured in float64): 2D h=2dx: 1.21e-3,
# 2D h=3dx: 1.6e-4, 3D h=1.5dx: 3.14e-3, 3D h=2dx: 5.5e-4.  The brief's 1e-3 therefore holds only where quoted.
@pytest.mark.parametrize(
    "dim,hdx,tol",
    [(2, 2.0, 1.5e-3), (2, 3.0, 3e-4), (3, 1.5, 3.5e-3), (3, 2.0, 1e-3)],
)
def test_kernel_lattice_normalisation(dim, hdx, tol):
    dx = 0.05
    h = hdx * dx
    alpha = wendland_c2_alpha(dim, h)
    pts = lattice_offsets(dim, dx, 2.0 * h + dx)  # includes points just outside the support (W must be 0)
    r = np.linalg.norm(pts, axis=1)
    out = wp.zeros(len(r), dtype=float, device=DEV)
    wp.launch(k_kernel_value, len(r), [f32_array(r), h, alpha, out], device=DEV)
    W = out.numpy().astype(np.float64)
    assert np.all(W[r >= 2.0 * h * (1 + 1e-6)] == 0.0)
    s = W.sum() * dx**dim
    assert abs(s - 1.0) < tol, f"lattice sum {s}"


def test_host_twin_equals_device():
    h = 0.2
    for dim in (2, 3):
        alpha = wendland_c2_alpha(dim, h)
        r = np.linspace(0.0, 2.3 * h, 1001).astype(np.float32)
        out = wp.zeros(len(r), dtype=float, device=DEV)
        wp.launch(k_kernel_value, len(r), [f32_array(r), h, alpha, out], device=DEV)
        host = np.array([wendland_c2_value(float(ri), h, alpha) for ri in r])
        assert host[0] == pytest.approx(alpha, rel=1e-14)  # W(0) = alpha
        assert np.all(host[r >= 2.0 * h] == 0.0)
        np.testing.assert_allclose(out.numpy(), host, rtol=1e-5, atol=1e-6 * alpha)


# ============================================================================ 2. gradient
def _random_pairs(dim, h, n, rng, qmin, qmax):
    d = rng.normal(size=(n, 3))
    if dim == 2:
        d[:, 2] = 0.0
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    q = rng.uniform(qmin, qmax, size=n)
    return d * (q * h)[:, None]


@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_antisymmetric_and_direction(dim):
    rng = np.random.default_rng(1)
    h = 0.1
    alpha = wendland_c2_alpha(dim, h)
    x_ji = _random_pairs(dim, h, 200, rng, 0.01, 1.99)
    x_ji = np.concatenate([x_ji, [[0, 0, 0], [2.0 * h, 0, 0], [0, 2.5 * h, 0]]])  # r = 0 and r >= 2h: zero
    n = len(x_ji)
    g_ij = wp.zeros(n, dtype=wp.vec3, device=DEV)
    g_ji = wp.zeros(n, dtype=wp.vec3, device=DEV)
    wp.launch(k_kernel_grad, n, [vec3_array(x_ji), h, alpha, g_ij], device=DEV)
    wp.launch(k_kernel_grad, n, [vec3_array(-x_ji), h, alpha, g_ji], device=DEV)
    a, b = g_ij.numpy().astype(np.float64), g_ji.numpy().astype(np.float64)
    # grad_i W_ij = -grad_j W_ji (exactly, in float32)
    np.testing.assert_array_equal(a, -b)
    m = n - 3
    # points from i towards j: parallel to x_ji with positive projection
    xs = x_ji[:m]
    cos = np.einsum("ka,ka->k", a[:m], xs) / (np.linalg.norm(a[:m], axis=1) * np.linalg.norm(xs, axis=1))
    assert np.all(cos > 1.0 - 1e-6)
    assert np.all(a[m:] == 0.0)
    if dim == 2:
        assert np.all(a[:, 2] == 0.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_matches_finite_difference(dim):
    """grad_i W_ij against a 4th-order central difference of the device W (eps = 0.01 h); 1e-4 relative."""
    rng = np.random.default_rng(2)
    h = 0.1
    alpha = wendland_c2_alpha(dim, h)
    x_ji = _random_pairs(dim, h, 100, rng, 0.1, 1.9)
    xi = rng.uniform(-0.5, 0.5, size=(len(x_ji), 3)) * 0.1
    if dim == 2:
        xi[:, 2] = 0.0
    xj = xi + x_ji
    # evaluate the analytic gradient at the float32 positions the FD sees
    xi32, xj32 = xi.astype(np.float32), xj.astype(np.float32)
    n = len(x_ji)
    g = wp.zeros(n, dtype=wp.vec3, device=DEV)
    gfd = wp.zeros(n, dtype=wp.vec3, device=DEV)
    wp.launch(k_kernel_grad, n, [vec3_array(xj32 - xi32), h, alpha, g], device=DEV)
    wp.launch(k_kernel_grad_fd, n, [vec3_array(xi32), vec3_array(xj32), 0.01 * h, h, alpha, gfd], device=DEV)
    a, b = g.numpy().astype(np.float64), gfd.numpy().astype(np.float64)
    err = np.linalg.norm(a - b, axis=1) / np.linalg.norm(a, axis=1)
    assert err.max() < 1e-4, f"max relative FD mismatch {err.max()}"


# lattice error of |M - I| for the exact kernel (float64): 2D h=2dx 8.0e-4, 3D h=1.5dx 6.2e-4, 3D h=2dx 5.9e-4
@pytest.mark.parametrize("dim,hdx", [(2, 2.0), (3, 1.5), (3, 2.0)])
def test_gradient_lattice_moment_is_identity(dim, hdx):
    dx = 0.05
    h = hdx * dx
    alpha = wendland_c2_alpha(dim, h)
    pts = lattice_offsets(dim, dx, 2.0 * h + dx)
    out = wp.zeros(1, dtype=wp.mat33, device=DEV)
    wp.launch(k_lattice_moment, 1, [vec3_array(pts), len(pts), h, alpha, dx**dim, out], device=DEV)
    M = out.numpy()[0].astype(np.float64)
    I = np.eye(3)
    if dim == 2:
        I[2, 2] = 0.0
    assert np.abs(M - I).max() < 1e-3, M


# ============================================================================ 3. renormalisation, solver path
def _solver(pset):
    from warp_sph.solver import Solver

    return Solver(pset, wp.get_device("cpu"), store_renormalisation=True)


def _periodic_scene(dim, n_per_side, periodic_y=True):
    dx = 1.0 / n_per_side
    sc = ws.Scene(dim=dim, dx=dx, model=ws.Model(c0=10.0, U_max=1.0, free_surface=False))
    if dim == 2:
        sc.add_fluid_box((0, 0), (1, 1))
        sc.set_periodic(x=True, y=periodic_y)
        sc.set_domain((0, 0), (1, 1))
    else:
        sc.add_fluid_box((0, 0, 0), (1, 1, 1))
        sc.set_periodic(x=True, y=True, z=True)
        sc.set_domain((0, 0, 0), (1, 1, 1))
    return sc.build()


@pytest.mark.parametrize("dim,n_side", [(2, 20), (3, 10)])
def test_solver_renormalisation_uniform_periodic(dim, n_side):
    pset = _periodic_scene(dim, n_side)
    assert pset.h == pytest.approx(2.0 * pset.dx)  # the default kernel in 2D and 3D (decision 020)
    assert pset.n == n_side**dim
    s = _solver(pset)
    s.evaluate(reduce_stats=False)
    L = s.scratch.L.numpy().astype(np.float64)
    lam = s.scratch.lam.numpy().astype(np.float64)
    nn = s.scratch.nneigh.numpy()
    fluid = pset.kind == Kind.FLUID
    # every particle sees the full stencil through the periodic images (lattice points at exactly r = R may be
    # counted or not, depending on float32 rounding: W and grad W vanish there)
    r = np.linalg.norm(lattice_offsets(dim, pset.dx, 2.0 * pset.h + pset.dx), axis=1)
    R = 2.0 * pset.h
    n_in, n_on = np.sum(r < R * (1 - 1e-6)) - 1, np.sum(r < R * (1 + 1e-6)) - 1
    assert np.all((nn[fluid] >= n_in) & (nn[fluid] <= n_on)), (nn.min(), nn.max(), n_in, n_on)
    err = np.abs(L[fluid] - np.eye(3)).max()
    assert err < 1e-3, f"max |L - I| = {err}"
    # L is M^-1 of the lattice moment (|M - I| ~ 6e-4 .. 8e-4), not the guard's fallback identity
    pts = lattice_offsets(dim, pset.dx, 2.0 * pset.h)
    out = wp.zeros(1, dtype=wp.mat33, device=DEV)
    wp.launch(k_lattice_moment, 1, [vec3_array(pts), len(pts), pset.h, wendland_c2_alpha(dim, pset.h),
                                    pset.dx**dim, out], device=DEV)
    M = out.numpy()[0].astype(np.float64)
    if dim == 2:
        M[2, 2] = 1.0
    assert np.abs(M - np.eye(3)).max() > 1e-4
    assert np.abs(L[fluid] - np.linalg.inv(M)).max() < 2e-5
    assert np.abs(lam[fluid] - 1.0).max() < 1e-3


def test_solver_grad_rho_linear_field_jittered():
    """Solver's <grad rho>^L of a linear density perturbation (periodic in x, free edges in y, jittered 0.2 dx):
    exact to 1e-4 relative for every particle, including the two free edge rows."""
    pset = _periodic_scene(2, 20, periodic_y=False)
    s = _solver(pset)
    rng = np.random.default_rng(5)
    dx = pset.dx
    x = pset.x.astype(np.float64) + rng.uniform(-0.2, 0.2, size=pset.x.shape) * dx
    x[:, 2] = 0.0
    x[:, 0] = np.mod(x[:, 0], 1.0)
    b = 3.0
    rhop = b * (x[:, 1] - 0.5)
    s.state.load(x, pset.v, rhop)
    s.evaluate(reduce_stats=False)
    g = s.scratch.grad_rho.numpy().astype(np.float64)
    lam = s.scratch.lam.numpy()
    edge = (x[:, 1] < dx) | (x[:, 1] > 1.0 - dx)
    assert edge.sum() == 40 and lam[edge].max() < 0.75  # the edge rows really have truncated support
    err = np.linalg.norm(g - np.array([0.0, b, 0.0]), axis=1) / b
    assert err.max() < 1e-4, f"max relative error {err.max()} (edge {err[edge].max()}, bulk {err[~edge].max()})"


# ============================================================================ 4. renormalised gradient, own kernel
def test_renormalised_gradient_linear_field_exact():
    rng = np.random.default_rng(7)
    nside, dx = 20, 0.05
    h = 2.0 * dx
    alpha = wendland_c2_alpha(2, h)
    ax = (np.arange(nside) + 0.5) * dx
    X, Y = np.meshgrid(ax, ax, indexing="ij")
    x = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    x[:, :2] += rng.uniform(-0.2, 0.2, size=(len(x), 2)) * dx
    V = dx * dx * rng.uniform(0.9, 1.1, size=len(x))  # V_j need not be uniform: the identity is exact for any V_j
    a0, b = 3.0, np.array([1.7, -0.9, 0.0])
    f = a0 + x @ b
    n = len(x)
    x32 = x.astype(np.float32)
    grad = wp.zeros(n, dtype=wp.vec3, device=DEV)
    raw = wp.zeros(n, dtype=wp.vec3, device=DEV)
    lam = wp.zeros(n, dtype=float, device=DEV)
    L = wp.zeros(n, dtype=wp.mat33, device=DEV)
    # f from the float32 positions, so that f_j - f_i is exactly linear in the x_ji the kernel sees
    f = a0 + x32.astype(np.float64) @ b
    wp.launch(k_renormalised_gradient, n, [vec3_array(x32), f32_array(V), f32_array(f), n, h, alpha,
                                           grad, raw, lam, L], device=DEV)
    g, graw, lam, L = grad.numpy(), raw.numpy(), lam.numpy(), L.numpy()
    dist = np.minimum.reduce([x[:, 0], 1 - x[:, 0], x[:, 1], 1 - x[:, 1]])
    interior = dist > 2.0 * h
    edge = dist < dx
    assert interior.sum() > 50 and edge.sum() > 50
    # the guard did not fall back to L = I anywhere (lambda > 0.1), and edge particles have truncated support
    assert lam.min() > 0.1 and lam[edge].max() < 0.75
    bn = np.linalg.norm(b)
    err = np.linalg.norm(g - b, axis=1) / bn
    assert err[interior].max() < 1e-4, err[interior].max()
    assert err[edge].max() < 1e-4, err[edge].max()
    # without L the edge gradient is badly wrong (so the check above is a real test of L)
    err_raw = np.linalg.norm(graw - b, axis=1) / bn
    assert err_raw[edge].min() > 0.1


def test_min_eigenvalue_and_guarded_inverse():
    """lambda_i (2x2 block / full 3x3, symmetrised) against numpy eigvalsh (1e-5 relative to ||M||); the guard
    returns M^-1 for a regular M and I for a near-singular one."""
    rng = np.random.default_rng(11)
    A = rng.normal(size=(64, 3, 3))
    M = np.einsum("kab,kcb->kac", A, A) * 0.3 + 0.2 * np.eye(3)  # SPD, well conditioned
    M[:8] += rng.normal(size=(8, 3, 3)) * 0.05  # slightly non-symmetric: the functions symmetrise
    M[-1] = np.diag([1.0, 1e-4, 1.0])  # near-singular: det < det_min and lambda < lam_min -> I
    M[-3] = np.diag([0.05, 10.0, 10.0])  # det = 5 > det_min but lambda < lam_min -> I
    M[-2] = np.diag([0.5, 0.5, 1.0])  # half-plane-like
    M = M.astype(np.float32)
    n = len(M)
    l2, l3 = wp.zeros(n, dtype=float, device=DEV), wp.zeros(n, dtype=float, device=DEV)
    L = wp.zeros(n, dtype=wp.mat33, device=DEV)
    wp.launch(k_eig_inverse, n, [wp.array(M, dtype=wp.mat33, device=DEV), 1e-4, 0.1, l2, l3, L], device=DEV)
    l2, l3, L = l2.numpy(), l3.numpy(), L.numpy()
    M64 = M.astype(np.float64)
    S = 0.5 * (M64 + np.transpose(M64, (0, 2, 1)))
    e2 = np.linalg.eigvalsh(S[:, :2, :2])[:, 0]
    e3 = np.linalg.eigvalsh(S)[:, 0]
    scale = np.linalg.norm(M64, axis=(1, 2))
    assert np.all(np.abs(l2 - e2) < 1e-5 * scale)
    assert np.all(np.abs(l3 - e3) < 1e-5 * scale)
    assert l2[-2] == pytest.approx(0.5, rel=1e-6)
    regular = (e3 > 0.1) & (np.abs(np.linalg.det(M64)) > 1e-4)
    assert regular.sum() > 40 and not regular[-1] and not regular[-3]
    inv = np.linalg.inv(M64[regular])
    assert np.abs(L[regular] - inv).max() < 1e-4 * np.abs(inv).max()
    np.testing.assert_array_equal(L[~regular], np.broadcast_to(np.eye(3), (int((~regular).sum()), 3, 3)))


# ============================================================================ 6. EOS
@pytest.mark.parametrize("gamma", [7.0, 1.0])
def test_tait_inverse_pair(gamma):
    rho0, c0 = 1000.0, 20.0
    B = rho0 * c0 * c0 / gamma
    p = np.concatenate([np.linspace(-0.05, 0.5, 201) * B, [0.0, 1e-3, -1e-3, 1.0]]).astype(np.float32)
    # density perturbations, some tiny: (1 + rho'/rho0)^gamma - 1 would lose most digits in float32
    rhop = np.resize(np.array([0.0, 1e-4, -1e-4, 1e-2, 5.0, -5.0, 40.0], np.float32), len(p))
    n = len(p)
    rp, pp, prh = (wp.zeros(n, dtype=float, device=DEV) for _ in range(3))
    wp.launch(k_eos, n, [f32_array(p), f32_array(rhop), rho0, c0, gamma, rp, pp, prh], device=DEV)
    rp, pp, prh = rp.numpy(), pp.numpy(), prh.numpy()
    p64, r64 = p.astype(np.float64), rhop.astype(np.float64)
    # inverse EOS against its analytic value (float64)
    np.testing.assert_allclose(rp, rho0 * ((1.0 + p64 / B) ** (1.0 / gamma) - 1.0), rtol=1e-6, atol=0.0)
    # round trip p -> rho' -> p
    np.testing.assert_allclose(pp, p64, rtol=1e-6, atol=0.0)
    # forward EOS against its analytic value
    np.testing.assert_allclose(prh, B * ((1.0 + r64 / rho0) ** gamma - 1.0), rtol=1e-6, atol=0.0)
    # p(rho0) = 0 and rho'(p = 0) = 0, exactly
    assert np.all(prh[rhop == 0.0] == 0.0) and np.all(rp[p == 0.0] == 0.0)


# ============================================================================ 7. small terms
def test_pair_terms():
    a = np.array([1.0, -2.0, 0.0, 3.0, 0.0, 0.5, -1.5], np.float32)
    b = np.array([2.0, 5.0, 0.0, 0.0, 4.0, 0.5, -0.5], np.float32)
    n = len(a)
    sw, dl, hm = (wp.zeros(n, dtype=float, device=DEV) for _ in range(3))
    wp.launch(k_pair_terms, n, [f32_array(a), f32_array(b), sw, dl, hm], device=DEV)
    sw, dl, hm = sw.numpy(), dl.numpy(), hm.numpy()
    # tensile switch F_ij = p_j + |p_i|, with p_i = a, p_j = b
    np.testing.assert_allclose(sw, b + np.abs(a), rtol=1e-7)
    # LES delta coefficient: harmonic mean 2 nu_i nu_j / (nu_i + nu_j), 0 when both vanish (only non-negative nu)
    nonneg = (a >= 0) & (b >= 0)
    s = a + b
    expected = np.where(s > 0, 2 * a * b / np.where(s > 0, s, 1), 0.0)
    np.testing.assert_allclose(dl[nonneg], expected[nonneg], rtol=1e-6, atol=0)
    assert dl[2] == 0.0 and np.isfinite(dl).all()
    assert dl[5] == pytest.approx(0.5, rel=1e-7)  # equal arguments: the mean is the value
    np.testing.assert_allclose(hm[nonneg], expected[nonneg], rtol=1e-6, atol=0)


def test_strain_rate_norm():
    s = -0.7
    G = np.zeros((4, 3, 3), np.float32)
    G[0, 0, 1] = s  # pure shear: ||D|| = |s|
    G[1, 1, 0] = s  # its transpose
    G[2] = np.array([[0, 0, 0], [0, 0, 0.0], [0, 0, 0]])  # zero
    G[3] = np.array([[0, 1.3, 0], [-1.3, 0, 0], [0, 0, 0]])  # rigid rotation: D = 0
    out = wp.zeros(4, dtype=float, device=DEV)
    wp.launch(k_strain_norm, 4, [wp.array(G, dtype=wp.mat33, device=DEV), out], device=DEV)
    o = out.numpy()
    assert o[0] == pytest.approx(abs(s), rel=1e-6)
    assert o[1] == pytest.approx(abs(s), rel=1e-6)
    assert o[2] == 0.0
    assert abs(o[3]) < 1e-6
    # a general G against the numpy definition sqrt(2 D:D)
    rng = np.random.default_rng(3)
    Gr = rng.normal(size=(3, 3)).astype(np.float32)
    wp.launch(k_strain_norm, 1, [wp.array(Gr[None], dtype=wp.mat33, device=DEV), out], device=DEV)
    D = 0.5 * (Gr + Gr.T).astype(np.float64)
    assert out.numpy()[0] == pytest.approx(math.sqrt(2.0 * np.sum(D * D)), rel=1e-6)


def _viscous_lattice_force(mode, hdx, s=1.0, mu=1.0e-3, xi=(0.31, 0.27, 0.0)):
    dx = 0.05
    h = hdx * dx
    alpha = wendland_c2_alpha(2, h)
    pts = lattice_offsets(2, dx, 2.0 * h)
    out = wp.zeros(1, dtype=wp.vec3, device=DEV)
    K = 2.0 * (2 + 2)
    wp.launch(
        k_viscous_lattice, 1,
        [vec3_array(pts), len(pts), wp.vec3(*xi), mode, s, K, mu, h, alpha, dx * dx, out], device=DEV,
    )
    return out.numpy()[0].astype(np.float64), K, h


def test_viscous_linear_shear_is_zero():
    s, mu = 2.5, 1.0e-3
    F, K, h = _viscous_lattice_force(0, 2.0, s=s, mu=mu)
    scale = K * mu * abs(s) / h  # size of a single neighbour's contribution
    assert np.abs(F).max() < 1e-4 * scale, F


# K pi_ij grad W approximates mu (lap u + 2 grad div u) (continuum value exact for K = 2(n+2)).  Lattice quadrature
# error of the exact kernel (float64): h=2dx -4.1 %, h=3dx -0.89 %, h=4dx -0.29 %  (~ (dx/h)^4).  The brief's 2 %
# is therefore met from h=3dx on; at the default h=2dx the test allows 5 %.
@pytest.mark.parametrize("hdx,tol", [(2.0, 0.05), (3.0, 0.02), (4.0, 0.005)])
def test_viscous_quadratic_shear_gives_laplacian(hdx, tol):
    mu = 1.0e-3
    F, _, _ = _viscous_lattice_force(1, hdx, mu=mu)  # u = (y^2, 0): lap u = (2, 0), div u = 0
    assert F[0] == pytest.approx(2.0 * mu, rel=tol)
    assert abs(F[1]) < 1e-4 * mu and abs(F[2]) == 0.0


def test_viscous_compressible_field_gives_lap_plus_2_grad_div():
    mu = 1.0e-3
    F, _, _ = _viscous_lattice_force(2, 3.0, mu=mu)  # u = (x^2, 0): lap u + 2 grad div u = (2 + 4, 0)
    assert F[0] == pytest.approx(6.0 * mu, rel=0.02)
    assert abs(F[1]) < 1e-4 * mu
