"""Post-processing kernels: per-particle vortex diagnostics and SPH sampling onto a grid.

    diagnostics   renormalised velocity gradient G_i, vorticity omega_i, Q_i (seed eq. 7), ||D_i||
                  (docs/model.md#operators)
    sample_grid   Shepard-normalised Q, |u| and the water colour function at grid nodes
    sample_points the same at arbitrary points (iso-surface vertices)

Conventions as in terms.py: x_ji = r_j - r_i, gW = grad_i W_ij, V_j = m_j / rho_j, G[a, b] = d u_a / d x_b.
"""
from functools import cache

import warp as wp

from .kernel_fn import wendland_c2, wendland_c2_grad
from .neighbours import Neighbours, neighbour_loop
from .params import FLUID, SPHParams
from .shifting import completed_min_eigenvalue, guarded_inverse
from .terms import renormalisation_matrix_term, strain_rate_norm, velocity_gradient_term

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


# ---------------------------------------------------------------- formulas
@wp.func
def strain_rate_tensor(G: wp.mat33):
    # D = (G + G^T) / 2
    return 0.5 * (G + wp.transpose(G))


@wp.func
def spin_tensor(G: wp.mat33):
    # W = (G - G^T) / 2
    return 0.5 * (G - wp.transpose(G))


@wp.func
def vorticity_vector(G: wp.mat33):
    # omega = curl u = (du_z/dy - du_y/dz, du_x/dz - du_z/dx, du_y/dx - du_x/dy)
    return wp.vec3(G[2, 1] - G[1, 2], G[0, 2] - G[2, 0], G[1, 0] - G[0, 1])


@wp.func
def q_criterion(G: wp.mat33):
    # seed eq. (7): Q = 1/2 (||W||^2 - ||D||^2), plain Frobenius norms (W:W, D:D)
    W = spin_tensor(G)
    D = strain_rate_tensor(G)
    return 0.5 * (wp.ddot(W, W) - wp.ddot(D, D))


@wp.func
def shepard_weight(r: float, h: float, alpha: float, V_j: float):
    # one term of the Shepard sum  sum_j W(x - x_j) V_j
    return wendland_c2(r, h, alpha) * V_j


# ---------------------------------------------------------------- per-particle diagnostics
@cache
def build_diagnostics(dim: int, periodic: bool, multiphase: bool):
    """The diagnostics kernel for one (dim, periodic, multiphase) configuration."""
    DET_MIN = 1.0e-3 if dim == 2 else 1.0e-4

    @wp.struct
    class DiagCtx:
        v: wp.array(dtype=wp.vec3)
        v_ext: wp.array(dtype=wp.vec3)
        rhop: wp.array(dtype=float)
        mass: wp.array(dtype=float)
        kind: wp.array(dtype=wp.int32)
        phase: wp.array(dtype=wp.int32)

    @wp.struct
    class DiagAcc:
        ui: wp.vec3
        M: wp.mat33
        G: wp.mat33

    @wp.func(inline=True)
    def diagnostics_pair(c: DiagCtx, a: DiagAcc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3):
        r = wp.length(x_ji)
        if r < prm.R and r > 1.0e-9 * prm.h:
            rho0_j = prm.rho0
            if wp.static(multiphase):
                rho0_j = prm.ph_rho0[c.phase[j]]
            V_j = c.mass[j] / (rho0_j + c.rhop[j])
            gW = wendland_c2_grad(x_ji, r, prm.h, prm.alpha)
            a.M += renormalisation_matrix_term(x_ji, gW, V_j)
            uj = c.v[j]
            if c.kind[j] != FLUID:
                uj = c.v_ext[j]  # wall velocity extrapolated by the walls pass (docs/model.md#walls)
            a.G += velocity_gradient_term(uj - a.ui, gW, V_j)
        return a

    diagnostics_loop = neighbour_loop(diagnostics_pair, DiagCtx, DiagAcc, dim, periodic, False)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def diagnostics(
        grid: wp.uint64,
        x: wp.array(dtype=wp.vec3),
        v: wp.array(dtype=wp.vec3),
        v_ext: wp.array(dtype=wp.vec3),
        rhop: wp.array(dtype=float),
        mass: wp.array(dtype=float),
        kind: wp.array(dtype=wp.int32),
        phase: wp.array(dtype=wp.int32),
        prm: SPHParams,
        G_out: wp.array(dtype=wp.mat33),
        omega_out: wp.array(dtype=wp.vec3),
        Q_out: wp.array(dtype=float),
        norm_D_out: wp.array(dtype=float),
    ):
        # the gradients pass of kernels/passes.py, restricted to M_i and grad u (docs/model.md#operators):
        # G = G_raw L^T; the one neighbour loop of kernels/neighbours.py over the hash grid (post-processing runs
        # outside the step)
        i = wp.tid()
        if kind[i] != FLUID:
            G_out[i] = wp.mat33(0.0)
            omega_out[i] = wp.vec3(0.0)
            Q_out[i] = 0.0
            norm_D_out[i] = 0.0
            return
        nb = Neighbours()
        nb.grid = grid
        c = DiagCtx()
        c.v = v
        c.v_ext = v_ext
        c.rhop = rhop
        c.mass = mass
        c.kind = kind
        c.phase = phase
        a = DiagAcc()
        a.ui = v[i]
        a.M = wp.mat33(0.0)
        a.G = wp.mat33(0.0)
        a = diagnostics_loop(nb, x, i, x[i], prm, c, a)
        M, lam = completed_min_eigenvalue(a.M, wp.static(dim))
        G = a.G * wp.transpose(guarded_inverse(M, lam, wp.static(DET_MIN), 0.1))
        G_out[i] = G
        omega_out[i] = vorticity_vector(G)
        Q_out[i] = q_criterion(G)
        norm_D_out[i] = strain_rate_norm(G)

    return diagnostics


# ---------------------------------------------------------------- grid sampling (fluid particles only)
@wp.func
def shepard_sums(grid: wp.uint64, xq: wp.vec3, x: wp.array(dtype=wp.vec3), vol: wp.array(dtype=float),
                 q_val: wp.array(dtype=float), speed: wp.array(dtype=float), water: wp.array(dtype=wp.int32),
                 h: float, alpha: float, R: float):
    # sums over the fluid particles j within R of xq: sum W V, sum Q W V, sum |u| W V, sum_(water) W V
    sw = float(0.0)
    sq = float(0.0)
    su = float(0.0)
    sc = float(0.0)
    q = wp.hash_grid_query(grid, xq, R)
    j = int(0)
    while wp.hash_grid_query_next(q, j):
        r = wp.length(x[j] - xq)
        if r < R:
            w = shepard_weight(r, h, alpha, vol[j])
            sw += w
            sq += q_val[j] * w
            su += speed[j] * w
            if water[j] != 0:
                sc += w
    return wp.vec4(sw, sq, su, sc)


@wp.func
def shepard_fields(s: wp.vec4):
    # Shepard-normalised Q and |u| (0 outside the fluid: sum W V < 1/2), and the colour function
    # c = sum_water W V / max(sum W V, 1): the water fraction inside the fluid, the plain kernel sum at a free surface
    Qn = float(0.0)
    un = float(0.0)
    if s[0] >= 0.5:
        Qn = s[1] / s[0]
        un = s[2] / s[0]
    return wp.vec3(Qn, un, s[3] / wp.max(s[0], 1.0))


@wp.kernel
def sample_grid(grid: wp.uint64, x: wp.array(dtype=wp.vec3), vol: wp.array(dtype=float),
                q_val: wp.array(dtype=float), speed: wp.array(dtype=float), water: wp.array(dtype=wp.int32),
                h: float, alpha: float, R: float, lower: wp.vec3, spacing: float, i_offset: int,
                Q_grid: wp.array3d(dtype=float), speed_grid: wp.array3d(dtype=float),
                colour_grid: wp.array3d(dtype=float)):
    # node (i + i_offset, j, k) of the grid with corner `lower` (slab i_offset.. of a chunked grid)
    i, j, k = wp.tid()
    xq = lower + wp.vec3(float(i + i_offset), float(j), float(k)) * spacing
    f = shepard_fields(shepard_sums(grid, xq, x, vol, q_val, speed, water, h, alpha, R))
    Q_grid[i, j, k] = f[0]
    speed_grid[i, j, k] = f[1]
    colour_grid[i, j, k] = f[2]


@wp.kernel
def sample_points(grid: wp.uint64, x: wp.array(dtype=wp.vec3), vol: wp.array(dtype=float),
                  q_val: wp.array(dtype=float), speed: wp.array(dtype=float), water: wp.array(dtype=wp.int32),
                  h: float, alpha: float, R: float, pts: wp.array(dtype=wp.vec3), speed_out: wp.array(dtype=float)):
    t = wp.tid()
    s = shepard_sums(grid, pts[t], x, vol, q_val, speed, water, h, alpha, R)
    un = float(0.0)
    if s[0] > 0.0:
        un = s[2] / s[0]  # |u| at a surface vertex: Shepard over whatever support there is
    speed_out[t] = un
