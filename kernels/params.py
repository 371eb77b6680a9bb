"""Run-time constants passed to every kernel (one struct, so a change of resolution never recompiles)."""
import warp as wp

from .enums import Kind

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.struct
class SPHParams:
    h: float  # smoothing length
    R: float  # support radius (= 2h for Wendland C2)
    alpha: float  # kernel normalisation alpha_n (docs/model.md#kernel)
    dx: float  # initial particle spacing
    W_dx: float  # W(dx), for the PST tensile correction (docs/model.md#shifting)
    rho0: float
    c0: float
    gamma: float
    mu: float  # dynamic viscosity
    gravity: wp.vec3  # body force per unit mass
    nu_delta_coef: float  # (C_delta l_delta)^2  (docs/model.md#density-diffusion; l_delta = delta_length_dx dx, else l)
    nu_delta_max: float  # cap of nu^delta: delta_cap h c0 (docs/decisions/001-nu-delta-cap.md), 1e30 = none
    sgs_mu_coef: float  # rho0 (C l)^2, C = C_S or C_sigma (Model.sgs_constant; docs/model.md#viscous)
    delta_h_c0: float  # classical delta-SPH coefficient delta h c0
    kappa_psi: float  # factor of psi_ji (docs/model.md#density-diffusion)
    K_visc: float  # 2(n+2)
    pst_coef: float  # Ma (2h) c0 = 2 h U_max      (docs/model.md#shifting)
    R_pst: float
    n_pst: float
    du_max: float  # limiter |du| <= U_max / 2
    lam_fs: float  # lambda < lam_fs: free surface
    lam_cand: float  # lambda < lam_cand: free-surface candidate (scan-region test)
    lam_splash: float  # lambda < lam_splash: no shifting
    n_min_neigh: int  # fewer neighbours: no shifting
    period: wp.vec3  # box length along periodic axes, 0 elsewhere
    box_lo: wp.vec3  # periodic box / domain lower corner
    box_hi: wp.vec3
    p_bg: float  # pressure level of the pair forces [Pa] (Model.background_pressure; 0 = gauge pressures)
    open_domain: int  # 1 (scenes with open boundaries): fluid past the box is outflow, removed (outside_domain)
    rho_ratio_min: float  # blow-up bounds on rho / rho0
    rho_ratio_max: float
    ph_rho_ratio_max: wp.vec4  # per phase: the upper bound at phase 0's pressure bound (resolve.upper_density_bounds)
    p_wall_min: float  # lower bound of extrapolated wall pressure (0: no suction above a free surface)
    cfl_ac: float
    cfl_force: float
    cfl_visc: float
    cfl_delta: float
    # per-phase constants (component = phase id; phase 0 = rho0, c0, gamma, mu above)
    ph_rho0: wp.vec4
    ph_c0: wp.vec4
    ph_gamma: wp.vec4
    ph_mu: wp.vec4
    c0_max: float  # largest c0 of all phases (time step)
    sgs_l2: float  # (C l)^2, C = C_S or C_sigma: mu^T_i = rho0_chi (C l)^2 D_sgs,i
    eps_int: float  # interface repulsion eps_chi (seed eq. 6)

# particle kinds (ParticleState.kind): the numbers of kernels/enums.py Kind
FLUID = wp.constant(int(Kind.FLUID))
WALL_FREE_SLIP = wp.constant(int(Kind.WALL_FREE_SLIP))
WALL_NO_SLIP = wp.constant(int(Kind.WALL_NO_SLIP))
INLET = wp.constant(int(Kind.INLET))
OUTLET = wp.constant(int(Kind.OUTLET))


@wp.func
def is_wall(k: int):
    return k == WALL_FREE_SLIP or k == WALL_NO_SLIP


@wp.func
def periodic_image_within(img: int, xi: wp.vec3, prm: SPHParams, r: float):
    # docs/model.md#periodic: image img in 0..26 encodes offsets {-1,0,1}^3 (x fastest); used only when i lies within
    # r of the face the image crosses (r = R for a pass, R + skin for the Verlet list build)
    o = wp.vec3(float(img % 3 - 1), float((img / 3) % 3 - 1), float(img / 9 - 1))
    use = bool(True)
    for a in range(3):
        if o[a] != 0.0:
            if prm.period[a] <= 0.0:
                use = False
            elif o[a] > 0.0 and xi[a] - prm.box_lo[a] >= r:
                use = False
            elif o[a] < 0.0 and prm.box_hi[a] - xi[a] >= r:
                use = False
    return use, wp.cw_mul(o, prm.period)


@wp.func
def periodic_image(img: int, xi: wp.vec3, prm: SPHParams):
    # periodic_image_within at the support radius R
    return periodic_image_within(img, xi, prm, prm.R)


@wp.func
def outside_domain(x: wp.vec3, prm: SPHParams):
    # x past the domain box along a non-periodic axis (docs/open-boundaries.md#leaving-the-domain)
    out = bool(False)
    for a in range(3):
        if prm.period[a] <= 0.0:
            if x[a] < prm.box_lo[a] or x[a] > prm.box_hi[a]:
                out = True
    return out
