"""The gradients pass: the auxiliary operators of one stage and the raw shifting velocity (docs/model.md#operators,
#shifting).

    M_i = sum_j V_j r_ji (x) grad_i W_ij;  L_i = M_i^-1 (guarded);  lambda_i = min eig M_i
    n_i = -L_i sum_j grad_i W_ij V_j (Marrone normal), and the truncation direction -sum_j grad_i W_ij V_j
    <grad rho>^L_i = L_i sum_j (rho_j - rho_i) grad_i W_ij V_j (multiphase: own phase and walls, with M^chi)
    G_i = sum_j u_ji (x) grad_i W_ij V_j L_i^T -> ||D_i|| = sqrt(2 D:D) (and D_sigma with the sigma model)
    du*_i = -Ma (2h) c0 sum_j [1 + R (W_ij / W(dr))^n] grad_i W_ij V_j   (Sun 2019; walls in the sum, du_w = 0)

Without the free-surface detection the wall and interface projections and the limiter are applied here; with it the
shift pass (kernels/vicinity.py) applies them after the surface treatment.
"""
from functools import cache

import warp as wp

from .eos import tait_density_perturbation
from .fields import Gradients, Particles
from .kernel_fn import wendland_c2, wendland_c2_grad
from .neighbours import Neighbours
from .params import FLUID, INLET, SPHParams
from .pass_config import PassConfig, loop_of
from .shifting import (
    guarded_inverse,
    min_eigenvalue_2d,
    min_eigenvalue_3d,
    shift_interface_projection,
    shift_limiter,
    shift_wall_projection,
    sun2019_shift_term,
)
from .terms import renormalisation_matrix_term, sigma_model_rate, strain_rate_norm, velocity_gradient_term

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.struct
class GradCtx:
    v: wp.array(dtype=wp.vec3)
    v_ext: wp.array(dtype=wp.vec3)
    rhop: wp.array(dtype=float)
    mass: wp.array(dtype=float)
    kind: wp.array(dtype=wp.int32)
    phase: wp.array(dtype=wp.int32)
    p: wp.array(dtype=float)
    p_wall_other: wp.array(dtype=float)
    update_shift: int


@wp.struct
class GradAcc:
    ui: wp.vec3
    rpi: float
    ci: int
    M: wp.mat33
    sgw: wp.vec3
    grho: wp.vec3
    G: wp.mat33
    dus: wp.vec3
    swall: wp.vec3
    nn: int
    Mchi: wp.mat33  # M over the own phase and the walls (for <grad rho>^L, docs/model.md#operators)
    other: wp.vec3  # sum over the other phase of grad W V: points towards the interface


def gradients_pair(cfg: PassConfig):
    """One neighbour j of fluid particle i: its terms of M_i, sum grad W V, <grad rho>, G and du*."""
    MULTI = cfg.multiphase
    OPEN = cfg.open_boundaries
    PST = cfg.pst
    NEED_GRAD_RHO = cfg.needs_grad_rho
    NEED_D = cfg.needs_strain_rate

    @wp.func(inline=True)
    def pair(c: GradCtx, a: GradAcc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3):
        r = wp.length(x_ji)
        if r < prm.R and r > 1.0e-9 * prm.h:
            kj = c.kind[j]
            rho0_j = prm.rho0
            if wp.static(MULTI):
                rho0_j = prm.ph_rho0[c.phase[j]]  # walls carry phase 0
            V_j = c.mass[j] / (rho0_j + c.rhop[j])
            gW = wendland_c2_grad(x_ji, r, prm.h, prm.alpha)
            a.nn += 1
            Mt = renormalisation_matrix_term(x_ji, gW, V_j)
            a.M += Mt
            a.sgw += gW * V_j
            fl_j = kj == FLUID
            if wp.static(OPEN):
                fl_j = fl_j or kj >= INLET
            if wp.static(MULTI):
                if fl_j and c.phase[j] != a.ci:
                    a.other += gW * V_j
                else:
                    if wp.static(NEED_GRAD_RHO):
                        a.Mchi += Mt
                        drj = c.rhop[j] - a.rpi
                        if not fl_j:  # the wall's density in this particle's phase, from p_w
                            pw = c.p[j]
                            if a.ci != 0:
                                pw = c.p_wall_other[j]
                            drj = tait_density_perturbation(pw, prm.ph_rho0[a.ci], prm.ph_c0[a.ci],
                                                            prm.ph_gamma[a.ci]) - a.rpi
                        a.grho += gW * (drj * V_j)
            elif wp.static(NEED_GRAD_RHO):
                a.grho += gW * ((c.rhop[j] - a.rpi) * V_j)
            if wp.static(NEED_D):
                uj = c.v[j]
                if not fl_j:
                    uj = c.v_ext[j]
                a.G += velocity_gradient_term(uj - a.ui, gW, V_j)
            if wp.static(PST):
                if c.update_shift != 0:
                    # walls in the sum (du_w = 0; docs/decisions/007-walls-in-the-shifting-sum.md); W(dr) at the
                    # lattice spacing (docs/model.md#shifting)
                    W = wendland_c2(r, prm.h, prm.alpha)
                    a.dus += sun2019_shift_term(W, prm.W_dx, prm.R_pst, prm.n_pst, gW, V_j)
                    if not fl_j:
                        a.swall += gW * V_j
        return a

    return pair


def gradients_start(cfg: PassConfig):
    """The context and the empty sums of fluid (or buffer) particle i."""
    MULTI = cfg.multiphase

    @wp.func(inline=True)
    def start(pa: Particles, p_wall_other: wp.array(dtype=float), prm: SPHParams, update_shift: int, i: int):
        c = GradCtx()
        c.v = pa.v
        c.v_ext = pa.v_ext
        c.rhop = pa.rhop
        c.mass = pa.mass
        c.kind = pa.kind
        c.phase = pa.phase
        c.p = pa.p
        c.p_wall_other = p_wall_other
        c.update_shift = update_shift
        a = GradAcc()
        a.ui = pa.v[i]
        a.rpi = pa.rhop[i]
        a.ci = int(0)
        if wp.static(MULTI):
            a.ci = pa.phase[i]
        a.M = wp.mat33(0.0)
        a.sgw = wp.vec3(0.0)
        a.grho = wp.vec3(0.0)
        a.G = wp.mat33(0.0)
        a.dus = wp.vec3(0.0)
        a.swall = wp.vec3(0.0)
        a.nn = int(0)
        a.Mchi = wp.mat33(0.0)
        a.other = wp.vec3(0.0)
        return c, a

    return start


def raw_shift(cfg: PassConfig):
    """du*_i from the sum (and, without the detection, its projections and limiter)."""
    MULTI = cfg.multiphase
    OPEN = cfg.open_boundaries
    FS = cfg.detection

    @wp.func(inline=True)
    def shift(a: GradAcc, prm: SPHParams, ki: int, shift_scale: wp.array(dtype=float), i: int):
        du = a.dus * (-prm.pst_coef)  # docs/model.md#shifting: du* = -Ma (2h) c0 sum[...]
        if wp.static(not FS):
            if wp.static(MULTI):
                du = shift_interface_projection(du, a.other)
            du = shift_limiter(shift_wall_projection(du, a.swall), prm.du_max)
            if wp.static(OPEN):
                du = du * shift_scale[i]  # ramped off near the buffers (docs/open-boundaries.md#shifting-ramp)
        if wp.static(OPEN):
            if ki != FLUID:
                du = wp.vec3(0.0)
        return du

    return shift


@cache
def gradients_kernel(cfg: PassConfig):
    DIM = cfg.dim
    OPEN = cfg.open_boundaries
    PST = cfg.pst
    NEED_GRAD_RHO = cfg.needs_grad_rho
    NEED_D = cfg.needs_strain_rate
    RENORM = cfg.renormalise_gradients
    SIGMA = cfg.smagorinsky and cfg.sgs_sigma  # sgs_rate written by the gradients pass
    STORE_L = cfg.store_renormalisation
    MULTI = cfg.multiphase
    DET_MIN = cfg.det_min
    gradients_loop = loop_of(cfg, gradients_pair(cfg), GradCtx, GradAcc)
    start = gradients_start(cfg)
    shift = raw_shift(cfg)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def gradients(nb: Neighbours, pa: Particles, p_wall_other: wp.array(dtype=float),
                  shift_scale: wp.array(dtype=float), prm: SPHParams, update_shift: int, g: Gradients):
        i = wp.tid()
        ki = pa.kind[i]
        if ki != FLUID:
            if wp.static(OPEN):
                if ki < INLET:
                    return
                # buffer particles: their gradients serve the fluid's delta-term and LES; they are not shifted
                g.du[i] = wp.vec3(0.0)
            else:
                return
        c, a = start(pa, p_wall_other, prm, update_shift, i)
        a = gradients_loop(nb, pa.x, i, pa.x[i], prm, c, a)
        M = a.M
        sgw = a.sgw
        if wp.static(DIM == 2):
            M[2, 2] = 1.0
            lam = min_eigenvalue_2d(M)
        else:
            lam = min_eigenvalue_3d(M)
        L = guarded_inverse(M, lam, wp.static(DET_MIN), 0.1)
        if wp.static(STORE_L):
            g.L[i] = L
        g.lam[i] = lam
        nrm = -(L * sgw)  # Marrone normal, points out of the fluid (docs/model.md#free-surface)
        ln = wp.length(nrm)
        if ln > 1.0e-12:
            nrm = nrm / ln
        g.nrm[i] = nrm
        ls = wp.length(sgw)
        if ls > 1.0e-12:
            # direction of the kernel truncation (projection normal, docs/model.md#shifting-near-surface)
            g.nrm_raw[i] = -sgw / ls
        else:
            g.nrm_raw[i] = nrm
        g.nneigh[i] = a.nn
        if wp.static(NEED_GRAD_RHO):
            if wp.static(MULTI):
                Mchi = a.Mchi
                if wp.static(DIM == 2):
                    Mchi[2, 2] = 1.0
                    lam_chi = min_eigenvalue_2d(Mchi)
                else:
                    lam_chi = min_eigenvalue_3d(Mchi)
                g.grad_rho[i] = guarded_inverse(Mchi, lam_chi, wp.static(DET_MIN), 0.1) * a.grho
            else:
                g.grad_rho[i] = L * a.grho
        if wp.static(MULTI):
            g.other_dir[i] = a.other
        if wp.static(NEED_D):
            G = a.G
            if wp.static(RENORM):
                G = G * wp.transpose(L)
            g.norm_D[i] = strain_rate_norm(G)
            if wp.static(SIGMA):
                g.sgs_rate[i] = sigma_model_rate(G)
        if wp.static(PST):
            if update_shift != 0:
                g.du[i] = shift(a, prm, ki, shift_scale, i)
                g.wall_dir[i] = a.swall

    return gradients


def launch_gradients(kernel: wp.Kernel, n: int, nb: Neighbours, pa: Particles, p_wall_other: wp.array,
                     shift_scale: wp.array, prm: SPHParams, update_shift: bool, out: Gradients, device,
                     block_dim: int) -> None:
    """Reads the particles (and the walls' p_wall_other, the buffers' shift_scale); writes every field of ``out``
    (du* and wall_dir only where update_shift)."""
    wp.launch(kernel, n, inputs=[nb, pa, p_wall_other, shift_scale, prm, int(update_shift)], outputs=[out],
              device=device, block_dim=block_dim)
