"""One function per term of the delta-LES-SPH equations (seed eq. 2-6, docs/model.md#equations).

Conventions (docs/model.md#notation): x_ji = r_j - r_i, u_ji = u_j - u_i, gW = grad_i W_ij (points from i to j),
V_j = m_j / rho_j.
Each function returns the contribution of one neighbour j to particle i; the caller sums.
"""
import warp as wp

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


# ----------------------------------------------------- continuity (docs/model.md#continuity, #density-diffusion; C1-C3)
@wp.func
def continuity_advection(rho_i: float, u_ji: wp.vec3, du_ji: wp.vec3, gW: wp.vec3, V_j: float):
    # C1: -rho_i (u_ji + du_ji) . grad_i W_ij V_j   (quasi-Lagrangian advection)
    return -rho_i * wp.dot(u_ji + du_ji, gW) * V_j


@wp.func
def continuity_shifting_flux(rho_i: float, du_i: wp.vec3, rho_j: float, du_j: wp.vec3, gW: wp.vec3, V_j: float):
    # C2: (rho_j du_j + rho_i du_i) . grad_i W_ij V_j
    return wp.dot(du_j * rho_j + du_i * rho_i, gW) * V_j


@wp.func
def renormalised_density_difference(
    drho_ji: float, grad_rho_i: wp.vec3, grad_rho_j: wp.vec3, x_ji: wp.vec3, r2: float, kappa: float
):
    # eq. (3): psi_ji = kappa [ (rho_j - rho_i) - 1/2 (<grad rho>_i^L + <grad rho>_j^L) . r_ji ] r_ji / |r_ji|^2
    return x_ji * (kappa * (drho_ji - 0.5 * wp.dot(grad_rho_i + grad_rho_j, x_ji)) / r2)


@wp.func
def molteni_density_difference(drho_ji: float, x_ji: wp.vec3, r2: float):
    # Molteni & Colagrossi 2009: psi_ji = 2 (rho_j - rho_i) r_ji / |r_ji|^2 (no gradient correction: not zero for a
    # hydrostatic density field)
    return x_ji * (2.0 * drho_ji / r2)


@wp.func
def harmonic_mean(a: float, b: float):
    # mu_ij = 2 a b / (a + b) (eq. 4), 0 when both vanish
    s = a + b
    m = float(0.0)
    if s > 0.0:
        m = 2.0 * a * b / s
    return m


@wp.func
def les_delta_coefficient(nu_i: float, nu_j: float):
    # eq. (3): delta_ij = 2 nu_i nu_j / (nu_i + nu_j), 0 when both vanish
    return harmonic_mean(nu_i, nu_j)


@wp.func
def delta_les_diffusion(delta_ij: float, psi_ji: wp.vec3, gW: wp.vec3, V_j: float):
    # C3, eq. (3): D_i += delta_ij psi_ji . grad_i W_ij V_j
    return delta_ij * wp.dot(psi_ji, gW) * V_j


@wp.func
def classical_delta_diffusion(delta_h_c0: float, psi_ji: wp.vec3, gW: wp.vec3, V_j: float):
    # Antuono 2012 delta-SPH baseline: D_i += delta h c0 psi_ji . grad_i W_ij V_j  (kappa = 2)
    return delta_h_c0 * wp.dot(psi_ji, gW) * V_j


# --------------------------------------------- momentum (docs/model.md#pressure, #viscous, #shifting-terms; M1-M3, F^v)
@wp.func
def tensile_switch_pressure(p_i: float, p_j: float):
    # eq. (5): F^p_ij = p_j + |p_i|
    return p_j + wp.abs(p_i)


@wp.func
def plain_pressure_sum(p_i: float, p_j: float):
    # classical symmetric form p_j + p_i (baseline that suffers the tensile instability)
    return p_j + p_i


@wp.func
def wall_pressure_sum(p_i: float, p_w: float):
    # fluid-wall pair under the switch: max(p_i, 0) + max(p_w, 0), never attractive and never amplified by a
    # negative p_i (our choice: the seed is silent on walls; both signed forms were measured to fail at the contact
    # line of the 2D dam break)
    return wp.max(p_i, 0.0) + wp.max(p_w, 0.0)


@wp.func
def density_weighted_pressure_sum(rho_i: float, p_i: float, rho_j: float, p_j: float):
    # Hu & Adams 2006 inter-particle pressure across a phase interface, 2 (rho_j p_i + rho_i p_j) / (rho_i + rho_j):
    # the light phase feels its own pressure, not the heavy phase's hydrostatic gradient smeared over the kernel
    return 2.0 * (rho_j * p_i + rho_i * p_j) / (rho_i + rho_j)


@wp.func
def impedance_velocity_weight(z_i: float, z_j: float):
    # cross-phase C1 weight 2 z_j / (z_i + z_j): i's continuity sees u* - u_i = z_j (u_j - u_i) / (z_i + z_j) twice,
    # u* the acoustic interface velocity without its dissipative part (SPHinXsys' NoRiemannSolver::AverageV; Rezavand,
    # Zhang & Hu 2020).  Water next to air: ~0 (air is a free surface to the water), air next to water: ~2 (water is a
    # moving wall to the air)
    return 2.0 * z_j / (z_i + z_j)


@wp.func
def impedance_pressure_sum(z_i: float, z_j: float, p_i: float, p_j: float):
    # cross-phase F^p_ij = 2 p* = 2 (z_j p_i + z_i p_j) / (z_i + z_j) (NoRiemannSolver::AverageP): the pair force
    # adjoint to the C1 weights above (A_ij p_i + A_ji p_j), so the cross pairs conserve energy and momentum, and
    # p_j of a stiff heavy neighbour reaches a light particle only through z_i / (z_i + z_j)
    return 2.0 * (z_j * p_i + z_i * p_j) / (z_i + z_j)


@wp.func
def interface_repulsion(eps: float, p_i: float, p_j: float, gW: wp.vec3, V_j: float):
    # seed eq. (6) over the other phase, implemented repulsive (docs/model.md#multiphase):
    # -eps (|p_i| + |p_j|) grad_i W_ij V_j
    return gW * (-eps * (wp.abs(p_i) + wp.abs(p_j)) * V_j)


@wp.func
def pressure_force(F_ij: float, gW: wp.vec3, V_j: float):
    # M1: -F^p_ij grad_i W_ij V_j   (force per unit volume; divide by rho_i)
    return gW * (-F_ij * V_j)


@wp.func
def viscous_smagorinsky(
    K: float, mu_ij: float, mu_t_ij: float, u_ji: wp.vec3, x_ji: wp.vec3, r2: float, gW: wp.vec3, V_j: float
):
    # eq. (4): F^v_i += K (mu_ij + mu^T_ij) pi_ij grad_i W_ij V_j,  pi_ij = u_ji . r_ji / |r_ji|^2
    pi_ij = wp.dot(u_ji, x_ji) / r2
    return gW * (K * (mu_ij + mu_t_ij) * pi_ij * V_j)


@wp.func
def viscous_morris(mu_eff: float, u_ji: wp.vec3, x_ji: wp.vec3, r2: float, gW: wp.vec3, V_j: float):
    # Morris et al. 1997 Laplacian form: 2 mu_eff u_ji (r_ji . grad_i W_ij) / |r_ji|^2 V_j.  It uses only the second
    # moment of the kernel (M_i = I), so on a lattice it is exact where eq. (4) carries the fourth-moment error
    # (-4% at h = 2 dx, -11% at h = 1.5 dx for a unidirectional shear); not angular-momentum conserving.
    return u_ji * (2.0 * mu_eff * wp.dot(x_ji, gW) / r2 * V_j)


@wp.func
def shifting_momentum_flux(
    rho_i: float, u_i: wp.vec3, du_i: wp.vec3, rho_j: float, u_j: wp.vec3, du_j: wp.vec3, gW: wp.vec3, V_j: float
):
    # M2 = div(rho u (x) du): [rho_j u_j (du_j . gW) + rho_i u_i (du_i . gW)] V_j
    return (u_j * (rho_j * wp.dot(du_j, gW)) + u_i * (rho_i * wp.dot(du_i, gW))) * V_j


@wp.func
def shifting_momentum_divergence(rho_i: float, u_i: wp.vec3, du_ji: wp.vec3, gW: wp.vec3, V_j: float):
    # M3 = -rho_i u_i div(du): -rho_i u_i (du_ji . gW) V_j   (docs/model.md#shifting-terms)
    return u_i * (-rho_i * wp.dot(du_ji, gW) * V_j)


# ------------------------------------------------- LES closures (docs/model.md#density-diffusion, #viscous, #constants)
@wp.func
def strain_rate_norm(G: wp.mat33):
    # ||D|| = sqrt(2 D:D), D = (G + G^T)/2   (seed text after eq. 3)
    D = 0.5 * (G + wp.transpose(G))
    return wp.sqrt(2.0 * wp.ddot(D, D))


@wp.func
def les_density_viscosity(nu_delta_coef: float, norm_D: float, nu_delta_max: float):
    # eq. (3): nu^delta = (C_delta l_delta)^2 ||D||, optionally capped at delta_cap h c0
    # (docs/decisions/001-nu-delta-cap.md; 1e30 = no cap)
    return wp.min(nu_delta_coef * norm_D, nu_delta_max)


@wp.func
def eddy_viscosity(sgs_mu_coef: float, norm_D: float):
    # eq. (4): mu^T = rho0 (C_S l)^2 ||D||  (with the sigma model: rho0 (C_sigma l)^2 D_sigma, sigma_model_rate)
    return sgs_mu_coef * norm_D


@wp.func
def sigma_model_rate(G: wp.mat33):
    # Nicoud, Baya Toda, Cabrit, Bose, Lee 2011 (Phys. Fluids 23, 085106): D_sigma = s3 (s1 - s2)(s2 - s3) / s1^2 from
    # the singular values s1 >= s2 >= s3 of the velocity gradient; zero for 2D flows (s3 = 0), pure shear (s2 = s3 =
    # 0), solid rotation (s1 = s2 = s3) and axisymmetric strain, cubic near walls
    U = wp.mat33()
    sv = wp.vec3()
    V = wp.mat33()
    wp.svd3(G, U, sv, V)  # U, V rotations: the smallest value may come out negative (det G < 0)
    a = wp.vec3(wp.abs(sv[0]), wp.abs(sv[1]), wp.abs(sv[2]))
    s1 = wp.max(a[0], wp.max(a[1], a[2]))
    s3 = wp.min(a[0], wp.min(a[1], a[2]))
    s2 = a[0] + a[1] + a[2] - s1 - s3
    out = float(0.0)
    if s1 > 1.0e-12:
        out = wp.max(s3 * (s1 - s2) * (s2 - s3) / (s1 * s1), 0.0)
    return out


# ---------------------------------------------------------------- auxiliary operators (docs/model.md#operators)
@wp.func
def renormalisation_matrix_term(x_ji: wp.vec3, gW: wp.vec3, V_j: float):
    # M_i += V_j (r_j - r_i) (x) grad_i W_ij ;  L_i = M_i^-1
    return wp.outer(x_ji, gW) * V_j


@wp.func
def velocity_gradient_term(u_ji: wp.vec3, gW: wp.vec3, V_j: float):
    # G_raw += V_j (u_j - u_i) (x) grad_i W_ij ;  G = G_raw L^T  (renormalised, docs/model.md#operators)
    return wp.outer(u_ji, gW) * V_j


@wp.func
def adami_wall_pressure_term(p_f: float, rho_f: float, x_wf: wp.vec3, g_minus_a: wp.vec3, W: float):
    # docs/model.md#walls numerator: p_f W_wf + (g - a_w) . rho_f r_wf W_wf,  r_wf = r_w - r_f
    return (p_f + rho_f * wp.dot(g_minus_a, x_wf)) * W




@wp.func
def wall_normal_velocity(u_wall: wp.vec3, mirror: wp.vec3):
    # the part of a wall's velocity that moves its surface: the normal one (mirror = offset to the image through
    # the surface; none known: all of it).  A sliding wall neither compresses nor expands the fluid beside it, so
    # continuity (C1) takes this part; with the tangential one, a lid's edge would be a spurious source or sink.
    out = u_wall
    lm = wp.length(mirror)
    if lm > 0.0:
        nw = mirror / lm
        out = nw * wp.dot(u_wall, nw)
    return out


@wp.func
def no_slip_wall_velocity(u_i: wp.vec3, u_wall: wp.vec3, u_adami: wp.vec3, mirror: wp.vec3, x_ji: wp.vec3, dx: float):
    # velocity a no-slip wall particle w shows fluid particle i in the viscous term.  With a known wall surface
    # (mirror = offset from w to its image through the surface, |mirror| = 2 d_w): linear extrapolation through the
    # wall, Morris et al. 1997: u_w = u_wall - (d_w / d_i)(u_i - u_wall), d_i >= dx/2.  Otherwise Adami's 2u_wall - u~.
    out = u_adami
    lm = wp.length(mirror)
    if lm > 0.0:
        nw = mirror / lm  # wall normal into the fluid
        dw = 0.5 * lm
        di = wp.max(-wp.dot(x_ji, nw) - dw, 0.5 * dx)  # x_i - x_w = -x_ji
        out = u_wall - (u_i - u_wall) * (dw / di)
    return out
