"""The diagnostics pass: per-particle vortex diagnostics of the current state (output only, outside the step).

    G_i = sum_j u_ji (x) grad_i W_ij V_j L_i^T   renormalised velocity gradient (docs/model.md#operators)
    omega_i = curl u, Q_i = 1/2 (||W||^2 - ||D||^2) (the paper's eq. 7), ||D_i|| = sqrt(2 D:D)

Conventions as in terms.py: x_ji = r_j - r_i, gW = grad_i W_ij, V_j = m_j / rho_j, G[a, b] = d u_a / d x_b.
"""
from functools import cache

import warp as wp

from .fields import Particles
from .kernel_fn import wendland_c2_grad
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
    # the paper's eq. (7): Q = 1/2 (||W||^2 - ||D||^2), plain Frobenius norms (W:W, D:D)
    W = spin_tensor(G)
    D = strain_rate_tensor(G)
    return 0.5 * (wp.ddot(W, W) - wp.ddot(D, D))


# ---------------------------------------------------------------- the pass
@wp.struct
class DiagAcc:
    ui: wp.vec3
    M: wp.mat33
    G: wp.mat33


def diagnostics_pair(multiphase: bool):
    """One neighbour j of fluid particle i: its terms of M_i and of the raw velocity gradient."""

    @wp.func(inline=True)
    def pair(c: Particles, a: DiagAcc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3):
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

    return pair


@cache
def diagnostics_kernel(dim: int, periodic: bool, multiphase: bool):
    """The diagnostics kernel for one (dim, periodic, multiphase) configuration (over the hash grid)."""
    DET_MIN = 1.0e-3 if dim == 2 else 1.0e-4
    diagnostics_loop = neighbour_loop(diagnostics_pair(multiphase), Particles, DiagAcc, dim, periodic, False)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def diagnostics(grid: wp.uint64, pa: Particles, prm: SPHParams, G_out: wp.array(dtype=wp.mat33),
                    omega_out: wp.array(dtype=wp.vec3), Q_out: wp.array(dtype=float),
                    norm_D_out: wp.array(dtype=float)):
        # the gradients pass (kernels/gradients.py), restricted to M_i and grad u (docs/model.md#operators):
        # G = G_raw L^T; the one neighbour loop of kernels/neighbours.py over the hash grid (post-processing runs
        # outside the step)
        i = wp.tid()
        if pa.kind[i] != FLUID:
            G_out[i] = wp.mat33(0.0)
            omega_out[i] = wp.vec3(0.0)
            Q_out[i] = 0.0
            norm_D_out[i] = 0.0
            return
        nb = Neighbours()
        nb.grid = grid
        a = DiagAcc()
        a.ui = pa.v[i]
        a.M = wp.mat33(0.0)
        a.G = wp.mat33(0.0)
        a = diagnostics_loop(nb, pa.x, i, pa.x[i], prm, pa, a)
        M, lam = completed_min_eigenvalue(a.M, wp.static(dim))
        G = a.G * wp.transpose(guarded_inverse(M, lam, wp.static(DET_MIN), 0.1))
        G_out[i] = G
        omega_out[i] = vorticity_vector(G)
        Q_out[i] = q_criterion(G)
        norm_D_out[i] = strain_rate_norm(G)

    return diagnostics


def launch_diagnostics(kernel: wp.Kernel, n: int, grid: int, pa: Particles, prm: SPHParams, G: wp.array,
                       omega: wp.array, Q: wp.array, norm_D: wp.array, device) -> None:
    """Reads the particles (and the walls' v_ext) over the hash grid ``grid``; writes G, omega, Q and ||D||."""
    wp.launch(kernel, n, inputs=[grid, pa, prm], outputs=[G, omega, Q, norm_D], device=device)
