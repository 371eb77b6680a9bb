"""The right-hand-side pass: d rho/dt and du/dt of every fluid particle (the paper's eq. 2-6, docs/model.md#equations).

    d rho_i/dt = C1 (+ C2) + D_i                       C1 advection, C2 shifting flux, D_i the delta-term (eq. 3)
    du_i/dt    = (M1 (+ M2 + M3) + F^v + F^int) / rho_i + g
                 M1 pressure (eq. 5, tensile switch), M2/M3 shifting terms, F^v viscous + Smagorinsky (eq. 4),
                 F^int interface repulsion (eq. 6)

and the maxima the time step is chosen from (|u + du|, |a|, nu + nu^T, nu^delta).  Each term is one function of
kernels/terms.py; the pair function composes them in a fixed order, so that every sum adds its terms in the same
order whatever the configuration compiles in.
"""
from functools import cache

import warp as wp

from .fields import Gradients, Particles
from .kernel_fn import wendland_c2_grad
from .neighbours import Neighbours
from .params import FLUID, INLET, WALL_NO_SLIP, SPHParams
from .pass_config import DIFFUSION_CLASSICAL, DIFFUSION_LES, DIFFUSION_MOLTENI, DIFFUSION_NONE, PassConfig, loop_of
from .shifting import FS_INTERIOR
from .terms import (
    classical_delta_diffusion,
    continuity_advection,
    continuity_shifting_flux,
    delta_les_diffusion,
    density_weighted_pressure_sum,
    eddy_viscosity,
    harmonic_mean,
    impedance_pressure_sum,
    impedance_velocity_weight,
    interface_repulsion,
    les_delta_coefficient,
    les_density_viscosity,
    molteni_density_difference,
    no_slip_wall_velocity,
    plain_pressure_sum,
    pressure_force,
    renormalised_density_difference,
    shifting_momentum_divergence,
    shifting_momentum_flux,
    tensile_switch_pressure,
    viscous_morris,
    viscous_smagorinsky,
    wall_normal_velocity,
    wall_pressure_sum,
)

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.struct
class RhsCtx:
    v: wp.array(dtype=wp.vec3)
    v_ext: wp.array(dtype=wp.vec3)
    rhop: wp.array(dtype=float)
    mass: wp.array(dtype=float)
    p: wp.array(dtype=float)
    kind: wp.array(dtype=wp.int32)
    phase: wp.array(dtype=wp.int32)
    p_wall_other: wp.array(dtype=float)
    grad_rho: wp.array(dtype=wp.vec3)
    norm_D: wp.array(dtype=float)
    sgs_rate: wp.array(dtype=float)  # the rate mu^T is made of (||D||, or D_sigma with the sigma model)
    du: wp.array(dtype=wp.vec3)
    wall_mirror: wp.array(dtype=wp.vec3)


@wp.struct
class RhsAcc:
    ui: wp.vec3
    rpi: float
    ci: int
    rho_i: float
    mu_i: float
    pi: float
    use_switch: int  # F^p_ij = p_j + |p_i| (else p_j + p_i)
    dui: wp.vec3
    gri: wp.vec3
    nu_d_i: float
    mu_t_i: float
    drho: float
    dens_diff: float
    force: wp.vec3


# ---------------------------------------------------------------------------------------------- the terms of a pair
def advection_terms(cfg: PassConfig):
    """C1 (cross-phase pairs impedance-weighted), C2, M2, M3 and the interface repulsion F^int of one pair."""
    PST = cfg.pst
    SHIFT_TERMS = cfg.shifting_terms and cfg.pst
    C2 = cfg.shifting_c2
    M3 = cfg.shifting_m3 and cfg.pst
    MULTI = cfg.multiphase
    IMPEDANCE = cfg.interface_pressure_impedance and cfg.multiphase

    @wp.func(inline=True)
    def terms(c: RhsCtx, a: RhsAcc, prm: SPHParams, j: int, fluid_j: bool, same: bool, rho_j: float, z_i: float,
              z_j: float, uj: wp.vec3, gW: wp.vec3, V_j: float):
        ui = a.ui
        dui = a.dui
        rho_i = a.rho_i
        duj = wp.vec3(0.0)
        if wp.static(PST):
            if fluid_j:
                duj = c.du[j]
        # C1 advection (walls: the normal part of their velocity)
        uc = uj
        if not fluid_j:
            uc = wall_normal_velocity(uj, c.wall_mirror[j])
        if wp.static(IMPEDANCE):
            if not same:  # i sees the acoustic interface velocity u*, not u_j
                a.drho += impedance_velocity_weight(z_i, z_j) * continuity_advection(
                    rho_i, uc - ui, duj - dui, gW, V_j)
            else:
                a.drho += continuity_advection(rho_i, uc - ui, duj - dui, gW, V_j)
        else:
            a.drho += continuity_advection(rho_i, uc - ui, duj - dui, gW, V_j)
        # C2, M2, M3 run over the phase and the walls (du_w = 0), so that near a wall they
        # pair with the wall part of C1 (docs/model.md#sums, as TrixiParticles does)
        if wp.static(SHIFT_TERMS):
            if same:  # C2 and M2 run over the own phase (and walls) only
                if wp.static(C2):
                    a.drho += continuity_shifting_flux(rho_i, dui, rho_j, duj, gW, V_j)
                a.force += shifting_momentum_flux(rho_i, ui, dui, rho_j, uj, duj, gW, V_j)
        if wp.static(M3):
            if same:
                a.force += shifting_momentum_divergence(rho_i, ui, duj - dui, gW, V_j)
        if wp.static(MULTI):
            if not same:  # eq. (6): repulsion between the phases (docs/model.md#multiphase)
                a.force += interface_repulsion(prm.eps_int, a.pi, c.p[j] + prm.p_bg, gW, V_j)  # at the level
        return a

    return terms


def diffusion_term(cfg: PassConfig):
    """The delta-term D_i of one fluid pair of the own phase (eq. 3; classical or Molteni's delta h c0)."""
    DIFF = cfg.diffusion

    @wp.func(inline=True)
    def term(c: RhsCtx, a: RhsAcc, prm: SPHParams, j: int, x_ji: wp.vec3, r2: float, gW: wp.vec3, V_j: float):
        if wp.static(DIFF != DIFFUSION_NONE):
            if wp.static(DIFF == DIFFUSION_MOLTENI):
                psi = molteni_density_difference(c.rhop[j] - a.rpi, x_ji, r2)
            else:
                psi = renormalised_density_difference(
                    c.rhop[j] - a.rpi, a.gri, c.grad_rho[j], x_ji, r2, prm.kappa_psi
                )
            if wp.static(DIFF == DIFFUSION_LES):
                nu_d_j = les_density_viscosity(prm.nu_delta_coef, c.norm_D[j], prm.nu_delta_max)
                a.dens_diff += delta_les_diffusion(les_delta_coefficient(a.nu_d_i, nu_d_j), psi, gW, V_j)
            else:
                a.dens_diff += classical_delta_diffusion(prm.delta_h_c0, psi, gW, V_j)
        return a

    return term


def pressure_term(cfg: PassConfig):
    """M1 = -F^p_ij grad_i W_ij V_j of one pair: the tensile switch (eq. 5), the plus form in the surface band, the
    wall pair, and the cross-phase forms (docs/model.md#pressure, #multiphase)."""
    SWITCH = cfg.tensile_switch
    MULTI = cfg.multiphase
    WEIGHTED_INTERFACE = cfg.interface_pressure_weighted
    IMPEDANCE = cfg.interface_pressure_impedance and cfg.multiphase

    @wp.func(inline=True)
    def term(c: RhsCtx, a: RhsAcc, prm: SPHParams, j: int, fluid_j: bool, same: bool, rho_j: float, z_i: float,
             z_j: float, gW: wp.vec3, V_j: float):
        pi = a.pi
        pj = c.p[j] + prm.p_bg  # both at the pair forces' pressure level (Model.background_pressure)
        cross = bool(False)
        if wp.static(MULTI and (WEIGHTED_INTERFACE or IMPEDANCE)):
            cross = not same
        if cross:
            if wp.static(IMPEDANCE):  # 2 p*, adjoint to the C1 weights
                F_ij = impedance_pressure_sum(z_i, z_j, pi, pj)
                if a.use_switch != 0:
                    # the switch as within the phase: p_j + |p_i| = (p_j + p_i) + (|p_i| - p_i), the same
                    # constant added to every pair of i (so zeroth-order consistent); |p_i| inside 2 p* instead
                    # pushed an air particle off the water by ~|p_a| and blew the two-layer tank up in 24 steps
                    F_ij += wp.abs(pi) - pi
                a.force += pressure_force(F_ij, gW, V_j)
            else:  # Hu & Adams 2006 density-weighted pressure
                a.force += pressure_force(density_weighted_pressure_sum(a.rho_i, pi, rho_j, pj), gW, V_j)
        else:
            if wp.static(MULTI):
                if not fluid_j and a.ci != 0:
                    pj = c.p_wall_other[j] + prm.p_bg  # the wall pressure extrapolated from this phase
            light_wall = bool(False)
            if wp.static(IMPEDANCE):
                # a further phase's wall pairs take its own sum, p_w + |p_i| under the switch, p_w + p_i under the
                # plain sum (tensile_switch_phases "first", the default): with max(p_i, 0) + max(p_w, 0) and the
                # switch its neighbours pushed an air particle at p < 0 by |p_i| into the wall; with it and the
                # plain sum the two-phase slug's air blew up at 0.59 s instead of reaching 0.97 s
                # (docs/multiphase-step.md#background).  Phase 0 keeps wall_pressure_sum
                light_wall = a.ci != 0
            if wp.static(SWITCH) and not fluid_j and not light_wall:
                a.force += pressure_force(wall_pressure_sum(pi, pj), gW, V_j)
            elif a.use_switch != 0:
                a.force += pressure_force(tensile_switch_pressure(pi, pj), gW, V_j)
            else:
                a.force += pressure_force(plain_pressure_sum(pi, pj), gW, V_j)
        return a

    return term


def viscous_term(cfg: PassConfig):
    """F^v of one pair: eq. (4) with mu_ij + mu^T_ij (harmonic means), fluid-wall pairs in Morris form (decision
    009); free-slip walls are left out (docs/model.md#no-slip)."""
    VISC = cfg.viscous or cfg.smagorinsky
    SMAG = cfg.smagorinsky
    MORRIS = cfg.viscous_morris
    MULTI = cfg.multiphase

    @wp.func(inline=True)
    def term(c: RhsCtx, a: RhsAcc, prm: SPHParams, j: int, kj: int, fluid_j: bool, cj: int, uj: wp.vec3,
             x_ji: wp.vec3, r2: float, gW: wp.vec3, V_j: float):
        if wp.static(VISC):
            if fluid_j or kj == WALL_NO_SLIP:
                ui = a.ui
                uv = uj
                mu_ij = a.mu_i  # walls take the fluid particle's mu and mu^T
                if wp.static(MULTI):
                    if fluid_j:
                        mu_ij = harmonic_mean(a.mu_i, prm.ph_mu[cj])
                mu_t_ij = float(0.0)
                if wp.static(SMAG):
                    mu_t_ij = a.mu_t_i
                    if fluid_j:
                        mu_t_j = eddy_viscosity(prm.sgs_mu_coef, c.sgs_rate[j])
                        if wp.static(MULTI):
                            mu_t_j = eddy_viscosity(prm.ph_rho0[cj] * prm.sgs_l2, c.sgs_rate[j])
                        mu_t_ij = harmonic_mean(a.mu_t_i, mu_t_j)
                if not fluid_j:
                    uv = no_slip_wall_velocity(ui, uj, c.v_ext[j], c.wall_mirror[j], x_ji, prm.dx)
                # fluid-wall pairs take the Morris form, for which the wall velocity above is built:
                # with eq. (4) a no-slip plate goes unstable (Couette 457 U) and fluid under a lid's
                # end is pulled along r_ij into the wall
                # (docs/decisions/009-no-slip-wall-pairs-morris.md)
                if wp.static(MORRIS) or not fluid_j:
                    a.force += viscous_morris(mu_ij + mu_t_ij, uv - ui, x_ji, r2, gW, V_j)
                else:
                    a.force += viscous_smagorinsky(prm.K_visc, mu_ij, mu_t_ij, uv - ui, x_ji, r2, gW, V_j)
        return a

    return term


def rhs_pair(cfg: PassConfig):
    """One neighbour j of fluid particle i: its terms, in the order C1, C2 | M2, M3, F^int, D_i, M1, F^v."""
    OPEN = cfg.open_boundaries
    MULTI = cfg.multiphase
    IMPEDANCE = cfg.interface_pressure_impedance and cfg.multiphase
    advection = advection_terms(cfg)
    diffusion = diffusion_term(cfg)
    pressure = pressure_term(cfg)
    viscous = viscous_term(cfg)

    @wp.func(inline=True)
    def pair(c: RhsCtx, a: RhsAcc, prm: SPHParams, i: int, j: int, x_ji: wp.vec3):
        r2 = wp.dot(x_ji, x_ji)
        if r2 < prm.R * prm.R and r2 > 1.0e-18 * prm.h * prm.h:
            r = wp.sqrt(r2)
            kj = c.kind[j]
            fluid_j = kj == FLUID
            if wp.static(OPEN):
                fluid_j = fluid_j or kj >= INLET  # buffer particles: fluid neighbours with du = 0
            rho_j = prm.rho0 + c.rhop[j]
            same = bool(True)  # j in F_chi or B (docs/model.md#sums)
            cj = int(0)
            if wp.static(MULTI):
                cj = c.phase[j]
                rho_j = prm.ph_rho0[cj] + c.rhop[j]
                same = (not fluid_j) or cj == a.ci
            V_j = c.mass[j] / rho_j
            gW = wendland_c2_grad(x_ji, r, prm.h, prm.alpha)
            uj = c.v[j]  # walls: prescribed wall velocity (docs/model.md#walls)
            z_i = float(1.0)
            z_j = float(1.0)
            if wp.static(IMPEDANCE):
                z_i = prm.ph_rho0[a.ci] * prm.ph_c0[a.ci]
                z_j = prm.ph_rho0[cj] * prm.ph_c0[cj]
            a = advection(c, a, prm, j, fluid_j, same, rho_j, z_i, z_j, uj, gW, V_j)
            if fluid_j and same:
                a = diffusion(c, a, prm, j, x_ji, r2, gW, V_j)
            a = pressure(c, a, prm, j, fluid_j, same, rho_j, z_i, z_j, gW, V_j)
            a = viscous(c, a, prm, j, kj, fluid_j, cj, uj, x_ji, r2, gW, V_j)
        return a

    return pair


# ---------------------------------------------------------------------------------------------- the kernel
def rhs_start(cfg: PassConfig):
    """The context and the particle's own values: rho_i, mu_i, nu^delta_i, mu^T_i, and how p_i enters F^p_ij (the
    switch, or in the free-surface band the plus form: docs/model.md#surface-band)."""
    PST = cfg.pst
    MULTI = cfg.multiphase
    NEED_GRAD_RHO = cfg.needs_grad_rho
    NEED_D = cfg.needs_strain_rate
    SWITCH = cfg.tensile_switch
    SURF_PLUS = cfg.surface_plus and cfg.tensile_switch
    SURF_BAND_FS = cfg.surface_band_detected and cfg.detection
    PLAIN_FURTHER = cfg.multiphase and cfg.tensile_switch and not cfg.switch_further_phases

    @wp.func(inline=True)
    def start(pa: Particles, p_wall_other: wp.array(dtype=float), g: Gradients, fs: wp.array(dtype=wp.int32),
              prm: SPHParams, i: int):
        a = RhsAcc()
        a.ui = pa.v[i]
        a.rpi = pa.rhop[i]
        a.ci = int(0)
        rho0_i = prm.rho0
        a.mu_i = prm.mu
        if wp.static(MULTI):
            a.ci = pa.phase[i]
            rho0_i = prm.ph_rho0[a.ci]
            a.mu_i = prm.ph_mu[a.ci]
        a.rho_i = rho0_i + a.rpi
        a.pi = pa.p[i] + prm.p_bg  # the pair forces' pressure level (Model.background_pressure)
        a.dui = wp.vec3(0.0)
        if wp.static(PST):
            a.dui = g.du[i]
        a.gri = wp.vec3(0.0)
        if wp.static(NEED_GRAD_RHO):
            a.gri = g.grad_rho[i]
        nd_i = float(0.0)
        sgs_i = float(0.0)  # the rate mu^T is made of: sgs_rate is norm_D itself unless the sigma model is on
        if wp.static(NEED_D):
            nd_i = g.norm_D[i]
            sgs_i = g.sgs_rate[i]
        a.nu_d_i = les_density_viscosity(prm.nu_delta_coef, nd_i, prm.nu_delta_max)
        a.mu_t_i = eddy_viscosity(prm.sgs_mu_coef, sgs_i)
        if wp.static(MULTI):
            a.mu_t_i = eddy_viscosity(rho0_i * prm.sgs_l2, sgs_i)  # rho0_chi (C l)^2 D_sgs
        a.use_switch = int(wp.static(int(SWITCH)))
        if wp.static(PLAIN_FURTHER):
            if a.ci != 0:
                a.use_switch = 0  # air at p ~ 0 under p_j + |p_i| gets ~|p|/(rho_a h) of one-sided kicks
        if wp.static(SURF_PLUS):
            in_band = bool(False)
            if wp.static(SURF_BAND_FS):
                # free-surface band (docs/model.md#surface-band): detected surface, vicinity or splash
                in_band = fs[i] != FS_INTERIOR
            else:
                in_band = g.lam[i] < prm.lam_cand  # free-surface band: lambda_i < lambda_candidate
            if in_band:
                a.use_switch = 0  # plus form (docs/decisions/003-surface-pressure-plus.md)
        a.drho = float(0.0)
        a.dens_diff = float(0.0)
        a.force = wp.vec3(0.0)
        c = RhsCtx()
        c.v = pa.v
        c.v_ext = pa.v_ext
        c.rhop = pa.rhop
        c.mass = pa.mass
        c.p = pa.p
        c.kind = pa.kind
        c.phase = pa.phase
        c.p_wall_other = p_wall_other
        c.grad_rho = g.grad_rho
        c.norm_D = g.norm_D
        c.sgs_rate = g.sgs_rate
        c.du = g.du
        c.wall_mirror = pa.wall_mirror
        return c, a

    return start


@cache
def rhs_kernel(cfg: PassConfig):
    DIFF = cfg.diffusion
    rhs_loop = loop_of(cfg, rhs_pair(cfg), RhsCtx, RhsAcc)
    start = rhs_start(cfg)

    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def rhs(nb: Neighbours, pa: Particles, p_wall_other: wp.array(dtype=float), g: Gradients,
            fs: wp.array(dtype=wp.int32), prm: SPHParams, reduce_stats: int, drho_dt: wp.array(dtype=float),
            dv_dt: wp.array(dtype=wp.vec3), stats: wp.array(dtype=float)):
        # reduce_stats: particles i < reduce_stats enter the dt maxima (0: none; under MPI the owned ones)
        i = wp.tid()
        if pa.kind[i] != FLUID:
            return
        c, a = start(pa, p_wall_other, g, fs, prm, i)
        a = rhs_loop(nb, pa.x, i, pa.x[i], prm, c, a)
        dr = a.drho + a.dens_diff
        acc = a.force / a.rho_i + prm.gravity
        drho_dt[i] = dr
        dv_dt[i] = acc
        if i < reduce_stats:
            wp.atomic_max(stats, 0, wp.length(a.ui + a.dui))
            wp.atomic_max(stats, 1, wp.length(acc))
            wp.atomic_max(stats, 2, (a.mu_i + a.mu_t_i) / a.rho_i)
            if wp.static(DIFF == DIFFUSION_LES):
                wp.atomic_max(stats, 3, a.nu_d_i)
            elif wp.static(DIFF == DIFFUSION_CLASSICAL or DIFF == DIFFUSION_MOLTENI):
                wp.atomic_max(stats, 3, prm.delta_h_c0)

    return rhs


def launch_rhs(kernel: wp.Kernel, n: int, nb: Neighbours, pa: Particles, p_wall_other: wp.array, grads: Gradients,
               fs: wp.array, prm: SPHParams, n_stats: int, drho_dt: wp.array, dv_dt: wp.array, stats: wp.array,
               device, block_dim: int) -> None:
    """Reads the particles, the walls' p_wall_other, the gradients pass's fields and the class fs; writes drho_dt and
    dv_dt, and folds the first n_stats particles into the dt maxima ``stats`` (|u + du|, |a|, nu + nu^T, nu^delta)."""
    wp.launch(kernel, n, inputs=[nb, pa, p_wall_other, grads, fs, prm, int(n_stats)], outputs=[drho_dt, dv_dt, stats],
              device=device, block_dim=block_dim)
