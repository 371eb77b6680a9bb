"""Finite-time Lyapunov exponent of the particles' flow map (Sun, Colagrossi, Marrone, Zhang 2016, CMAME
"Detection of Lagrangian Coherent Structures in the SPH framework").

Particle i sits at r_i at t0 and at X_i at t0 + T.  Over the neighbours j of i at t0 (positions r, volumes V at t0):

    F_i = [sum_j (X_j - X_i) (x) grad_i W_ij V_j] L_i,   L_i = M_i^-1,   M_i = sum_j (r_j - r_i) (x) grad_i W_ij V_j
    C_i = F_i^T F_i,   sigma_i = ln sqrt(lambda_max(C_i)) / |T|

Conventions as in terms.py: x_ji = r_j - r_i, gW = grad_i W_ij (points from i towards j).  F_raw = Phi M for an affine
flow map X = Phi r + b, so F = F_raw M^-1 = Phi wherever M is invertible (truncated supports included).
"""
from functools import cache

import warp as wp

from .kernel_fn import wendland_c2_grad
from .neighbours import Neighbours, nearest_image_shift, neighbour_loop
from .params import SPHParams
from .shifting import completed_min_eigenvalue
from .terms import renormalisation_matrix_term

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


# ---------------------------------------------------------------- formulas
@wp.func
def flow_map_gradient_term(X_ji: wp.vec3, gW: wp.vec3, V_j: float):
    # Sun et al. 2016 (CMAME) eq. for F: F_raw += V_j (X_j(t0+T) - X_i(t0+T)) (x) grad_i W_ij(t0);  F = F_raw L_i
    return wp.outer(X_ji, gW) * V_j


@wp.func
def cauchy_green_tensor(F: wp.mat33):
    # Sun et al. 2016: right Cauchy-Green deformation tensor C = F^T F
    return wp.transpose(F) * F


@wp.func
def max_eigenvalue_2d(C: wp.mat33):
    # largest eigenvalue of the symmetric 2x2 block of C
    a = C[0, 0]
    d = C[1, 1]
    b = 0.5 * (C[0, 1] + C[1, 0])
    return 0.5 * (a + d) + wp.sqrt(wp.max(0.25 * (a - d) * (a - d) + b * b, 0.0))


@wp.func
def max_eigenvalue_3d(C: wp.mat33):
    # largest eigenvalue of the symmetrised 3x3 C
    S = 0.5 * (C + wp.transpose(C))
    Q = wp.mat33()
    d = wp.vec3()
    wp.eig3(S, Q, d)
    return wp.max(d[0], wp.max(d[1], d[2]))


@wp.func
def ftle_value(lam_max: float, T: float):
    # Sun et al. 2016 / Shadden et al. 2005: sigma = ln sqrt(lambda_max(C)) / |T|
    return 0.5 * wp.log(lam_max) / wp.abs(T)


# ---------------------------------------------------------------- per-particle FTLE
@wp.struct
class FtleCtx:
    x1: wp.array(dtype=wp.vec3)  # positions at t0 + T
    vol: wp.array(dtype=float)  # volumes at t0
    Xi: wp.vec3  # x1[i]


@wp.struct
class FtleAcc:
    M: wp.mat33  # renormalisation matrix at t0
    Fr: wp.mat33  # un-renormalised flow-map gradient


@cache
def build_ftle(dim: int, periodic: bool):
    """The FTLE kernel for one (dim, periodic) configuration (periodic: image queries at t0, nearest image at t1)."""

    @wp.func(inline=True)
    def ftle_pair(c: FtleCtx, a: FtleAcc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3):
        r = wp.length(x_ji)
        if r < prm.R and r > 1.0e-9 * prm.h:
            gW = wendland_c2_grad(x_ji, r, prm.h, prm.alpha)
            X_ji = c.x1[j] - c.Xi
            if wp.static(periodic):
                X_ji = X_ji - nearest_image_shift(X_ji, prm)  # a separation unwrapped across a periodic face
            a.M += renormalisation_matrix_term(x_ji, gW, c.vol[j])
            a.Fr += flow_map_gradient_term(X_ji, gW, c.vol[j])
        return a

    ftle_loop = neighbour_loop(ftle_pair, FtleCtx, FtleAcc, dim, periodic, False)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def ftle(
        nb: Neighbours,
        x0: wp.array(dtype=wp.vec3),
        x1: wp.array(dtype=wp.vec3),
        vol: wp.array(dtype=float),
        prm: SPHParams,
        T: float,
        lam_min: float,
        F_out: wp.array(dtype=wp.mat33),
        sigma_out: wp.array(dtype=float),
        lam_out: wp.array(dtype=float),
    ):
        # nb.grid: hash grid of x0 (cell >= prm.R); sigma = NaN where min eig(M) < lam_min (too few neighbours)
        i = wp.tid()
        c = FtleCtx()
        c.x1 = x1
        c.vol = vol
        c.Xi = x1[i]
        a = FtleAcc()
        a.M = wp.mat33(0.0)
        a.Fr = wp.mat33(0.0)
        a = ftle_loop(nb, x0, i, x0[i], prm, c, a)
        M, lam = completed_min_eigenvalue(a.M, wp.static(dim))
        lam_out[i] = lam
        if lam < lam_min:
            F_out[i] = wp.mat33(0.0)
            sigma_out[i] = wp.nan
            return
        F = a.Fr * wp.inverse(M)
        if wp.static(dim == 2):
            F[2, 2] = 1.0
            lam_C = max_eigenvalue_2d(cauchy_green_tensor(F))
        else:
            lam_C = max_eigenvalue_3d(cauchy_green_tensor(F))
        F_out[i] = F
        sigma_out[i] = ftle_value(lam_C, T)

    return ftle


def launch_ftle(grid: wp.HashGrid, x0: wp.array, x1: wp.array, vol: wp.array, prm: SPHParams, window: float,
                dim: int, periodic: bool, lam_min: float = 0.1, device=None):
    """Launch the FTLE kernel over the n = len(x0) particles: returns (F (n,) mat33, sigma (n,) float [1/s],
    lam (n,) float = min eigenvalue of M_i), device arrays.  x0, x1: vec3 positions at t0 and t0 + window [m]; vol:
    volumes m / rho at t0 [m^3]; grid: built on x0 with cell >= prm.R; prm: h, R, alpha, and for periodic runs
    period, box_lo, box_hi."""
    n = x0.shape[0]
    dev = device if device is not None else x0.device
    F = wp.empty(n, dtype=wp.mat33, device=dev)
    sigma = wp.empty(n, dtype=float, device=dev)
    lam = wp.empty(n, dtype=float, device=dev)
    if n:
        nb = Neighbours()
        nb.grid = grid.id
        wp.launch(build_ftle(int(dim), bool(periodic)), n,
                  [nb, x0, x1, vol, prm, float(window), float(lam_min)], [F, sigma, lam], device=dev)
    return F, sigma, lam
