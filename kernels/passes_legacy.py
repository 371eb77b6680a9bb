"""The passes before the one-loop kernels (one hash-grid loop copied into every pass), kept unchanged for A/B benchmarks:
Performance(legacy_passes=True).  The solver uses kernels/passes.py.

Fused neighbour-loop passes of one RK stage (docs/model.md#stage), specialised per physics configuration.

``build_passes(cfg)`` closes over a :class:`PassConfig` and uses ``wp.static`` so that a term a scene switches off
is not compiled into its kernels.  Passes, in order (right: the seed's equation or the section of docs/model.md):

    eos           p_i = f(rho_i) for fluid particles                                   (seed eq. 1)
    walls         Adami 2012 extrapolation of p, rho, u onto dummy wall particles      (#walls)
    gradients     M_i, L_i, lambda_i, Marrone normal, <grad rho>^L, grad u -> ||D||,   (#operators, #shifting)
                  raw PST du*
    free_surface  scan-region test (free-surface class)                                (#free-surface)
    shift         vicinity class, free-surface projection and limiter of du            (#shifting)
    rhs           d rho/dt and du/dt: C1-C3, M1-M3, viscous + Smagorinsky, gravity     (seed eq. 2-5)
"""
from dataclasses import dataclass
from functools import cache

import warp as wp

from .eos import tait_density_perturbation, tait_pressure
from .kernel_fn import wendland_c2, wendland_c2_grad
from .params import FLUID, INLET, WALL_NO_SLIP, SPHParams, is_wall, periodic_image
from .shifting import (
    FS_INTERIOR,
    FS_SPLASH,
    FS_SURFACE,
    FS_VICINITY,
    guarded_inverse,
    marrone_scan_region_blocks,
    min_eigenvalue_2d,
    min_eigenvalue_3d,
    shift_free_surface_projection,
    shift_interface_projection,
    shift_limiter,
    shift_wall_projection,
    sun2019_shift_term,
)
from .terms import (
    classical_delta_diffusion,
    continuity_advection,
    continuity_shifting_flux,
    continuity_shifting_flux_difference,
    delta_les_diffusion,
    density_weighted_pressure_sum,
    harmonic_mean,
    interface_repulsion,
    interface_repulsion_weighted,
    les_delta_coefficient,
    les_density_viscosity,
    molteni_density_difference,
    no_slip_wall_velocity,
    plain_pressure_sum,
    pressure_force,
    renormalisation_matrix_term,
    renormalised_density_difference,
    shifting_momentum_divergence,
    shifting_momentum_flux,
    shifting_momentum_flux_difference,
    smagorinsky_viscosity,
    strain_rate_norm,
    tensile_switch_pressure,
    velocity_gradient_term,
    viscous_morris,
    viscous_smagorinsky,
    wall_normal_velocity,
    wall_pressure_sum,
)

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})

DIFFUSION_NONE = 0
DIFFUSION_CLASSICAL = 1
DIFFUSION_LES = 2
DIFFUSION_MOLTENI = 3  # classical delta h c0 with the un-renormalised psi (Molteni & Colagrossi 2009)


@dataclass(frozen=True)
class PassConfig:
    """Compile-time switches: one set of kernels is compiled per distinct value."""

    dim: int = 2
    periodic: bool = False  # any periodic axis (image queries)
    diffusion: int = DIFFUSION_LES
    viscous: bool = True  # laminar viscosity term
    smagorinsky: bool = True  # mu^T term
    tensile_switch: bool = True  # p_j + |p_i| (else p_j + p_i)
    surface_pressure: int = 1  # in the free-surface band (lambda_i < lambda_candidate): 0 switch as in the
    # interior (seed), 1 plus form p_j + p_i (Sun 2018, docs/model.md#surface-band), 2 switch with p_i clamped at
    # >= 0: p_j + max(p_i, 0)
    surface_band_detected: bool = False  # the band is Marrone's detected surface + vicinity + splash particles
    # (Sun 2018's free-surface region) where the detection runs (pst and free_surface), else lambda_i < lambda_cand
    pst: bool = True  # Sun 2019 shifting velocity
    free_surface: bool = True  # Marrone detection + projection of du
    shifting_terms: bool = True  # M2 and (with shifting_c2) C2 (the consistent-PST terms)
    shifting_c2: bool = True  # C2, the shifting flux of the continuity equation
    shifting_m3: bool = False  # M3 = -rho u div(du)
    renormalise_gradients: bool = True  # L_i in grad u (docs/model.md#operators)
    viscous_morris: bool = False  # Morris 1997 Laplacian instead of eq. (4)
    shift_walls_in_sum: bool = False  # wall particles in the PST sum (else fluid only + wall projection)
    shifting_terms_difference: bool = False  # C2/M2 in difference form (else the seed's sum form)
    surface_shift_zero: bool = True  # du = 0 for surface and vicinity particles (else projected)
    pst_local_spacing: bool = False  # W(dr) of the tensile correction from the particle's own volume
    multiphase: bool = False  # phase-restricted sums, per-phase EOS, interface force (docs/model.md#sums)
    interface_pressure_weighted: bool = False  # cross-phase pairs: density-weighted p (else the switch, as the seed)
    interface_repulsion_weighted: bool = False  # eq. (6) with density-weighted |p| (else the seed's |p_i| + |p_j|)
    store_renormalisation: bool = False  # write L_i out (diagnostics and tests; 36 B per particle)
    surface_scatter: bool = True  # performance only: vicinity marked by the surface particles (see Performance)
    open_boundaries: bool = False  # inlet/outlet buffer particles act as fluid neighbours (docs/open-boundaries.md)


@cache
def build_passes(cfg: PassConfig):
    DIM = cfg.dim
    NIMG = 3**DIM if cfg.periodic else 1
    IMG0 = 9 if DIM == 2 else 0  # 2D images are the z-offset-0 slice of the 27
    PERIODIC = cfg.periodic
    DIFF = cfg.diffusion
    VISC = cfg.viscous or cfg.smagorinsky
    SMAG = cfg.smagorinsky
    SWITCH = cfg.tensile_switch
    SURF_MODE = cfg.surface_pressure if cfg.tensile_switch else 0
    SURF_BAND_FS = cfg.surface_band_detected and cfg.pst and cfg.free_surface
    PST = cfg.pst
    FS = cfg.free_surface and cfg.pst
    SHIFT_TERMS = cfg.shifting_terms and cfg.pst
    C2 = cfg.shifting_c2
    M3 = cfg.shifting_m3 and cfg.pst
    NEED_GRAD_RHO = cfg.diffusion != DIFFUSION_NONE and cfg.diffusion != DIFFUSION_MOLTENI
    NEED_D = cfg.diffusion == DIFFUSION_LES or cfg.smagorinsky
    RENORM = cfg.renormalise_gradients
    MORRIS = cfg.viscous_morris
    SHIFT_WALLS = cfg.shift_walls_in_sum
    SHIFT_DIFF = cfg.shifting_terms_difference
    SURF_SHIFT_ZERO = cfg.surface_shift_zero
    SCATTER = cfg.surface_scatter
    STORE_L = cfg.store_renormalisation
    MULTI = cfg.multiphase
    PST_LOCAL = cfg.pst_local_spacing
    WEIGHTED_INTERFACE = cfg.interface_pressure_weighted
    WEIGHTED_REPULSION = cfg.interface_repulsion_weighted
    DET_MIN = 1.0e-3 if DIM == 2 else 1.0e-4
    OPEN = cfg.open_boundaries

    # ------------------------------------------------------------------ eos
    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def eos(kind: wp.array(dtype=wp.int32), phase: wp.array(dtype=wp.int32), rhop: wp.array(dtype=float),
            p: wp.array(dtype=float), prm: SPHParams):
        i = wp.tid()
        fl = kind[i] == FLUID
        if wp.static(OPEN):
            fl = fl or kind[i] >= INLET  # buffer particles: p from their prescribed density
        if fl:
            if wp.static(MULTI):
                c = phase[i]  # per-phase Tait EOS (docs/model.md#eos)
                p[i] = tait_pressure(rhop[i], prm.ph_rho0[c], prm.ph_c0[c], prm.ph_gamma[c])
            else:
                p[i] = tait_pressure(rhop[i], prm.rho0, prm.c0, prm.gamma)

    # ------------------------------------------------------------------ walls (Adami 2012, docs/model.md#walls)
    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def walls(
        grid: wp.uint64,
        x: wp.array(dtype=wp.vec3),
        v: wp.array(dtype=wp.vec3),
        rhop: wp.array(dtype=float),
        kind: wp.array(dtype=wp.int32),
        phase: wp.array(dtype=wp.int32),
        p: wp.array(dtype=float),
        v_ext: wp.array(dtype=wp.vec3),
        prm: SPHParams,
        p_wall_other: wp.array(dtype=float),
    ):
        i = wp.tid()
        ki = kind[i]
        if not is_wall(ki):
            return
        xi = x[i]
        sw = float(0.0)
        sp = float(0.0)
        sw1 = float(0.0)  # multiphase: the same sums over phases >= 1, so that each phase sees its own p_w
        sp1 = float(0.0)
        su = wp.vec3(0.0)
        g_minus_a = prm.gravity  # fixed walls: a_w = 0
        for img in range(wp.static(NIMG)):
            use = bool(True)
            shift = wp.vec3(0.0)
            if wp.static(PERIODIC):
                use, shift = periodic_image(img + wp.static(IMG0), xi, prm)
            if use:
                q = wp.hash_grid_query(grid, xi + shift, prm.R)
                j = int(0)
                while wp.hash_grid_query_next(q, j):
                    fl_j = kind[j] == FLUID
                    if wp.static(OPEN):
                        fl_j = fl_j or kind[j] >= INLET
                    if fl_j:
                        x_ji = x[j] - xi - shift
                        r = wp.length(x_ji)
                        if r < prm.R:
                            W = wendland_c2(r, prm.h, prm.alpha)
                            rho_j = prm.rho0 + rhop[j]
                            other = bool(False)
                            if wp.static(MULTI):
                                rho_j = prm.ph_rho0[phase[j]] + rhop[j]
                                other = phase[j] != 0
                            # r_wf = r_w - r_f = -x_ji
                            pj = (p[j] - rho_j * wp.dot(g_minus_a, x_ji)) * W
                            if other:
                                sp1 += pj
                                sw1 += W
                            else:
                                sp += pj
                                sw += W
                            su += v[j] * W
        if wp.static(MULTI):
            pw1 = float(0.0)
            if sw1 > 1.0e-6 * prm.alpha:
                pw1 = wp.max(sp1 / sw1, prm.p_wall_min)
            p_wall_other[i] = pw1
        swu = sw + sw1
        if swu > 1.0e-6 * prm.alpha:
            pw = float(0.0)
            if sw > 1.0e-6 * prm.alpha:
                pw = wp.max(sp / sw, prm.p_wall_min)
            p[i] = pw
            rhop[i] = tait_density_perturbation(pw, prm.rho0, prm.c0, prm.gamma)
            ut = su / swu
            if ki == WALL_NO_SLIP:
                v_ext[i] = 2.0 * v[i] - ut
            else:
                v_ext[i] = ut
        else:
            p[i] = 0.0
            rhop[i] = 0.0
            v_ext[i] = v[i]

    # ------------------------------------------------------------------ pass A: gradients and raw shifting
    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def gradients(
        grid: wp.uint64,
        x: wp.array(dtype=wp.vec3),
        v: wp.array(dtype=wp.vec3),
        v_ext: wp.array(dtype=wp.vec3),
        rhop: wp.array(dtype=float),
        mass: wp.array(dtype=float),
        kind: wp.array(dtype=wp.int32),
        phase: wp.array(dtype=wp.int32),
        p: wp.array(dtype=float),
        p_wall_other: wp.array(dtype=float),
        prm: SPHParams,
        update_shift: int,
        other_dir_out: wp.array(dtype=wp.vec3),
        L_out: wp.array(dtype=wp.mat33),
        lam_out: wp.array(dtype=float),
        nrm_out: wp.array(dtype=wp.vec3),
        grad_rho_out: wp.array(dtype=wp.vec3),
        norm_D_out: wp.array(dtype=float),
        du_out: wp.array(dtype=wp.vec3),
        nneigh_out: wp.array(dtype=wp.int32),
        wall_dir_out: wp.array(dtype=wp.vec3),
        nrm_raw_out: wp.array(dtype=wp.vec3),
        shift_scale: wp.array(dtype=float),
    ):
        i = wp.tid()
        ki = kind[i]
        if ki != FLUID:
            if wp.static(OPEN):
                if ki < INLET:
                    return
                # buffer particles: their gradients serve the fluid's delta-term and LES; they are not shifted
                du_out[i] = wp.vec3(0.0)
            else:
                return
        xi = x[i]
        ui = v[i]
        rpi = rhop[i]
        W_ref = prm.W_dx  # W(dr) of the PST tensile correction (docs/model.md#shifting)
        if wp.static(PST_LOCAL):
            rho0_i = prm.rho0
            if wp.static(MULTI):
                rho0_i = prm.ph_rho0[phase[i]]
            # the particle's own spacing V_i^(1/n): a uniformly compressed lattice (hydrostatic column) then gets
            # the same correction as the initial one, instead of a shift from dense to sparse
            W_ref = wendland_c2(wp.pow(mass[i] / (rho0_i + rpi), 1.0 / float(DIM)), prm.h, prm.alpha)
        M = wp.mat33(0.0)
        sgw = wp.vec3(0.0)
        grho = wp.vec3(0.0)
        G = wp.mat33(0.0)
        dus = wp.vec3(0.0)
        swall = wp.vec3(0.0)
        nn = int(0)
        ci = int(0)
        Mchi = wp.mat33(0.0)  # M over the own phase and the walls (for <grad rho>^L, docs/model.md#operators)
        other = wp.vec3(0.0)  # sum over the other phase of grad W V: points towards the interface
        if wp.static(MULTI):
            ci = phase[i]
        for img in range(wp.static(NIMG)):
            use = bool(True)
            shift = wp.vec3(0.0)
            if wp.static(PERIODIC):
                use, shift = periodic_image(img + wp.static(IMG0), xi, prm)
            if use:
                q = wp.hash_grid_query(grid, xi + shift, prm.R)
                j = int(0)
                while wp.hash_grid_query_next(q, j):
                    x_ji = x[j] - xi - shift
                    r = wp.length(x_ji)
                    if r < prm.R and r > 1.0e-9 * prm.h:
                        kj = kind[j]
                        rho0_j = prm.rho0
                        if wp.static(MULTI):
                            rho0_j = prm.ph_rho0[phase[j]]  # walls carry phase 0
                        V_j = mass[j] / (rho0_j + rhop[j])
                        gW = wendland_c2_grad(x_ji, r, prm.h, prm.alpha)
                        nn += 1
                        Mt = renormalisation_matrix_term(x_ji, gW, V_j)
                        M += Mt
                        sgw += gW * V_j
                        fl_j = kj == FLUID
                        if wp.static(OPEN):
                            fl_j = fl_j or kj >= INLET
                        if wp.static(MULTI):
                            if fl_j and phase[j] != ci:
                                other += gW * V_j
                            else:
                                if wp.static(NEED_GRAD_RHO):
                                    Mchi += Mt
                                    drj = rhop[j] - rpi
                                    if not fl_j:  # the wall's density in this particle's phase, from p_w
                                        pw = p[j]
                                        if ci != 0:
                                            pw = p_wall_other[j]
                                        drj = tait_density_perturbation(pw, prm.ph_rho0[ci], prm.ph_c0[ci],
                                                                        prm.ph_gamma[ci]) - rpi
                                    grho += gW * (drj * V_j)
                        elif wp.static(NEED_GRAD_RHO):
                            grho += gW * ((rhop[j] - rpi) * V_j)
                        if wp.static(NEED_D):
                            uj = v[j]
                            if not fl_j:
                                uj = v_ext[j]
                            G += velocity_gradient_term(uj - ui, gW, V_j)
                        if wp.static(PST):
                            if update_shift != 0:
                                if fl_j or wp.static(SHIFT_WALLS):
                                    W = wendland_c2(r, prm.h, prm.alpha)
                                    dus += sun2019_shift_term(W, W_ref, prm.R_pst, prm.n_pst, gW, V_j)
                                if not fl_j:
                                    swall += gW * V_j
        if wp.static(DIM == 2):
            M[2, 2] = 1.0
            lam = min_eigenvalue_2d(M)
        else:
            lam = min_eigenvalue_3d(M)
        L = guarded_inverse(M, lam, wp.static(DET_MIN), 0.1)
        if wp.static(STORE_L):
            L_out[i] = L
        lam_out[i] = lam
        nrm = -(L * sgw)  # Marrone normal, points out of the fluid (docs/model.md#free-surface)
        ln = wp.length(nrm)
        if ln > 1.0e-12:
            nrm = nrm / ln
        nrm_out[i] = nrm
        ls = wp.length(sgw)
        if ls > 1.0e-12:
            # direction of the kernel truncation (projection normal, docs/model.md#shifting-near-surface)
            nrm_raw_out[i] = -sgw / ls
        else:
            nrm_raw_out[i] = nrm
        nneigh_out[i] = nn
        if wp.static(NEED_GRAD_RHO):
            if wp.static(MULTI):
                if wp.static(DIM == 2):
                    Mchi[2, 2] = 1.0
                    lam_chi = min_eigenvalue_2d(Mchi)
                else:
                    lam_chi = min_eigenvalue_3d(Mchi)
                grad_rho_out[i] = guarded_inverse(Mchi, lam_chi, wp.static(DET_MIN), 0.1) * grho
            else:
                grad_rho_out[i] = L * grho
        if wp.static(MULTI):
            other_dir_out[i] = other
        if wp.static(NEED_D):
            if wp.static(RENORM):
                G = G * wp.transpose(L)
            norm_D_out[i] = strain_rate_norm(G)
        if wp.static(PST):
            if update_shift != 0:
                du = dus * (-prm.pst_coef)  # docs/model.md#shifting: du* = -Ma (2h) c0 sum[...]
                if wp.static(not FS):
                    if wp.static(MULTI):
                        du = shift_interface_projection(du, other)
                    du = shift_limiter(shift_wall_projection(du, swall), prm.du_max)
                    if wp.static(OPEN):
                        du = du * shift_scale[i]  # ramped off near the buffers (docs/open-boundaries.md#shifting-ramp)
                if wp.static(OPEN):
                    if ki != FLUID:
                        du = wp.vec3(0.0)
                du_out[i] = du
                wall_dir_out[i] = swall

    # -------------------------------------------------- pass B: free-surface class (docs/model.md#free-surface)
    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def free_surface(
        grid: wp.uint64,
        x: wp.array(dtype=wp.vec3),
        kind: wp.array(dtype=wp.int32),
        lam: wp.array(dtype=float),
        nrm: wp.array(dtype=wp.vec3),
        nneigh: wp.array(dtype=wp.int32),
        prm: SPHParams,
        fs_out: wp.array(dtype=wp.int32),
    ):
        i = wp.tid()
        if kind[i] != FLUID:
            return
        xi = x[i]
        li = lam[i]
        ni = nrm[i]
        s = prm.R / 3.0
        cls = FS_INTERIOR
        test = bool(False)
        if li < prm.lam_fs:
            cls = FS_SURFACE
        elif li < prm.lam_cand:
            cls = FS_SURFACE
            test = True
        scan = bool(True)
        if wp.static(SCATTER):
            scan = test  # only candidates need the scan (the reference path visits every neighbour anyway)
        for img in range(wp.static(NIMG)):
            use = scan
            shift = wp.vec3(0.0)
            if wp.static(PERIODIC):
                if scan:
                    use, shift = periodic_image(img + wp.static(IMG0), xi, prm)
            if use:
                q = wp.hash_grid_query(grid, xi + shift, prm.R)
                j = int(0)
                while wp.hash_grid_query_next(q, j):
                    x_ji = x[j] - xi - shift
                    r = wp.length(x_ji)
                    if test and r < prm.R and r > 1.0e-9 * prm.h:
                        if marrone_scan_region_blocks(x_ji, r, ni, s, wp.static(DIM)):
                            cls = FS_INTERIOR
                            test = False
        if li < prm.lam_splash or nneigh[i] < prm.n_min_neigh:
            cls = FS_SPLASH
        fs_out[i] = cls

    # ------------------------------------------------------------------ pass B2: vicinity, scattered (performance)
    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def mark_vicinity(
        grid: wp.uint64,
        x: wp.array(dtype=wp.vec3),
        kind: wp.array(dtype=wp.int32),
        prm: SPHParams,
        fs: wp.array(dtype=wp.int32),
    ):
        # a surface or splash particle marks its interior fluid neighbours as vicinity (the same set as the
        # neighbour search of pass C in the reference path).  Concurrent writes store the same value, and a
        # thread reading its own class only asks "surface or splash?", which INTERIOR -> VICINITY never changes.
        i = wp.tid()
        if kind[i] != FLUID:
            return
        ci = fs[i]
        if ci != FS_SURFACE and ci != FS_SPLASH:
            return
        xi = x[i]
        for img in range(wp.static(NIMG)):
            use = bool(True)
            shift = wp.vec3(0.0)
            if wp.static(PERIODIC):
                use, shift = periodic_image(img + wp.static(IMG0), xi, prm)
            if use:
                q = wp.hash_grid_query(grid, xi + shift, prm.R)
                j = int(0)
                while wp.hash_grid_query_next(q, j):
                    if j != i and kind[j] == FLUID:
                        if fs[j] == FS_INTERIOR:
                            if wp.length(x[j] - xi - shift) < prm.R:
                                fs[j] = FS_VICINITY

    # ------------------------------------------------------------------ pass C: vicinity + du modification
    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def shift(
        grid: wp.uint64,
        x: wp.array(dtype=wp.vec3),
        kind: wp.array(dtype=wp.int32),
        nrm: wp.array(dtype=wp.vec3),
        wall_dir: wp.array(dtype=wp.vec3),
        other_dir: wp.array(dtype=wp.vec3),
        prm: SPHParams,
        fs: wp.array(dtype=wp.int32),
        du: wp.array(dtype=wp.vec3),
        shift_scale: wp.array(dtype=float),
    ):
        i = wp.tid()
        if kind[i] != FLUID:
            return
        xi = x[i]
        cls = fs[i]
        # surface particles project along the truncation direction -sum grad W V: du* is dominated by exactly
        # that vector there, and the renormalised (Marrone) normal, a few degrees off it, left a large spurious
        # tangential shift (measured: corner vortices in the hydrostatic tank)
        n = nrm[i]
        if cls == FS_INTERIOR and wp.static(not SCATTER):
            for img in range(wp.static(NIMG)):
                use = bool(True)
                shift = wp.vec3(0.0)
                if wp.static(PERIODIC):
                    use, shift = periodic_image(img + wp.static(IMG0), xi, prm)
                if use:
                    q = wp.hash_grid_query(grid, xi + shift, prm.R)
                    j = int(0)
                    while wp.hash_grid_query_next(q, j):
                        if kind[j] == FLUID and j != i:
                            cj = fs[j]
                            if cj == FS_SURFACE or cj == FS_SPLASH:
                                x_ji = x[j] - xi - shift
                                if wp.length(x_ji) < prm.R:
                                    cls = FS_VICINITY
            # vicinity particles too: the <grad lambda> normal left the same spurious tangential shift one to three
            # layers below a flat surface (docs/decisions/005-no-shifting-at-the-surface.md), so it is not computed
        dui = shift_free_surface_projection(du[i], n, cls)
        if wp.static(SURF_SHIFT_ZERO):
            if cls != FS_INTERIOR:
                # no shifting within one support of the free surface (TrixiParticles' variant,
                # docs/decisions/005-no-shifting-at-the-surface.md)
                dui = wp.vec3(0.0)
        if wp.static(MULTI):
            dui = shift_interface_projection(dui, other_dir[i])
        dui = shift_limiter(shift_wall_projection(dui, wall_dir[i]), prm.du_max)
        if wp.static(OPEN):
            dui = dui * shift_scale[i]  # ramped off near the buffers (docs/open-boundaries.md#shifting-ramp)
        du[i] = dui
        # neighbours only test fs for SURFACE/SPLASH, which this write (INTERIOR -> VICINITY) never sets: no race
        fs[i] = cls

    # ------------------------------------------------------------------ pass D: right-hand sides (eq. 2-5)
    @wp.kernel(module="unique", module_options={"enable_backward": False})
    def rhs(
        grid: wp.uint64,
        x: wp.array(dtype=wp.vec3),
        v: wp.array(dtype=wp.vec3),
        v_ext: wp.array(dtype=wp.vec3),
        rhop: wp.array(dtype=float),
        mass: wp.array(dtype=float),
        p: wp.array(dtype=float),
        kind: wp.array(dtype=wp.int32),
        phase: wp.array(dtype=wp.int32),
        p_wall_other: wp.array(dtype=float),
        grad_rho: wp.array(dtype=wp.vec3),
        norm_D: wp.array(dtype=float),
        du: wp.array(dtype=wp.vec3),
        lam: wp.array(dtype=float),
        fs: wp.array(dtype=wp.int32),
        wall_mirror: wp.array(dtype=wp.vec3),
        prm: SPHParams,
        reduce_stats: int,  # particles i < reduce_stats enter the dt maxima (0: none; under MPI the owned ones)
        drho_dt: wp.array(dtype=float),
        dv_dt: wp.array(dtype=wp.vec3),
        stats: wp.array(dtype=float),
    ):
        i = wp.tid()
        if kind[i] != FLUID:
            return
        xi = x[i]
        ui = v[i]
        rpi = rhop[i]
        ci = int(0)
        rho0_i = prm.rho0
        mu_i = prm.mu
        if wp.static(MULTI):
            ci = phase[i]
            rho0_i = prm.ph_rho0[ci]
            mu_i = prm.ph_mu[ci]
        rho_i = rho0_i + rpi
        pi = p[i]
        dui = wp.vec3(0.0)
        if wp.static(PST):
            dui = du[i]
        gri = wp.vec3(0.0)
        if wp.static(NEED_GRAD_RHO):
            gri = grad_rho[i]
        nd_i = float(0.0)
        if wp.static(NEED_D):
            nd_i = norm_D[i]
        nu_d_i = les_density_viscosity(prm.nu_delta_coef, nd_i, prm.nu_delta_max)
        mu_t_i = smagorinsky_viscosity(prm.mu_t_coef, nd_i)
        if wp.static(MULTI):
            mu_t_i = smagorinsky_viscosity(rho0_i * prm.smag_l2, nd_i)  # rho0_chi (C_S l)^2 ||D||
        use_switch = bool(wp.static(SWITCH))
        p_own = pi  # p_i as it enters F^p_ij
        if wp.static(SURF_MODE != 0):
            in_band = bool(False)
            if wp.static(SURF_BAND_FS):
                # free-surface band (docs/model.md#surface-band): detected surface, vicinity or splash
                in_band = fs[i] != FS_INTERIOR
            else:
                in_band = lam[i] < prm.lam_cand  # free-surface band: lambda_i < lambda_candidate
            if in_band:
                if wp.static(SURF_MODE == 1):
                    use_switch = False  # plus form
                else:
                    p_own = wp.max(pi, 0.0)  # a surface particle's suction neither pulls nor pushes its neighbours
        drho = float(0.0)
        dens_diff = float(0.0)
        force = wp.vec3(0.0)
        for img in range(wp.static(NIMG)):
            use = bool(True)
            shift = wp.vec3(0.0)
            if wp.static(PERIODIC):
                use, shift = periodic_image(img + wp.static(IMG0), xi, prm)
            if use:
                q = wp.hash_grid_query(grid, xi + shift, prm.R)
                j = int(0)
                while wp.hash_grid_query_next(q, j):
                    x_ji = x[j] - xi - shift
                    r2 = wp.dot(x_ji, x_ji)
                    if r2 < prm.R * prm.R and r2 > 1.0e-18 * prm.h * prm.h:
                        r = wp.sqrt(r2)
                        kj = kind[j]
                        fluid_j = kj == FLUID
                        if wp.static(OPEN):
                            fluid_j = fluid_j or kj >= INLET  # buffer particles: fluid neighbours with du = 0
                        rho_j = prm.rho0 + rhop[j]
                        same = bool(True)  # j in F_chi or B (docs/model.md#sums)
                        cj = int(0)
                        if wp.static(MULTI):
                            cj = phase[j]
                            rho_j = prm.ph_rho0[cj] + rhop[j]
                            same = (not fluid_j) or cj == ci
                        V_j = mass[j] / rho_j
                        gW = wendland_c2_grad(x_ji, r, prm.h, prm.alpha)
                        uj = v[j]  # walls: prescribed wall velocity (docs/model.md#walls)
                        duj = wp.vec3(0.0)
                        if wp.static(PST):
                            if fluid_j:
                                duj = du[j]
                        # C1 advection (walls: the normal part of their velocity)
                        uc = uj
                        if not fluid_j:
                            uc = wall_normal_velocity(uj, wall_mirror[j])
                        drho += continuity_advection(rho_i, uc - ui, duj - dui, gW, V_j)
                        # C2, M2, M3 run over the phase and the walls (du_w = 0), so that near a wall they
                        # pair with the wall part of C1 (docs/model.md#sums, as TrixiParticles does)
                        if wp.static(SHIFT_TERMS):
                            if same:  # C2 and M2 run over the own phase (and walls) only
                                if wp.static(SHIFT_DIFF):
                                    if wp.static(C2):
                                        drho += continuity_shifting_flux_difference(rho_i, dui, rho_j, duj, gW, V_j)
                                    force += shifting_momentum_flux_difference(rho_i, ui, dui, rho_j, uj, duj, gW, V_j)
                                else:
                                    if wp.static(C2):
                                        drho += continuity_shifting_flux(rho_i, dui, rho_j, duj, gW, V_j)
                                    force += shifting_momentum_flux(rho_i, ui, dui, rho_j, uj, duj, gW, V_j)
                        if wp.static(M3):
                            if same:
                                force += shifting_momentum_divergence(rho_i, ui, duj - dui, gW, V_j)
                        if wp.static(MULTI):
                            if not same:  # seed eq. (6): repulsion between the phases (docs/model.md#multiphase)
                                if wp.static(WEIGHTED_REPULSION):
                                    force += interface_repulsion_weighted(prm.eps_int, rho_i, pi, rho_j, p[j], gW, V_j)
                                else:
                                    force += interface_repulsion(prm.eps_int, pi, p[j], gW, V_j)
                        if fluid_j and same:
                            if wp.static(DIFF != DIFFUSION_NONE):
                                if wp.static(DIFF == DIFFUSION_MOLTENI):
                                    psi = molteni_density_difference(rhop[j] - rpi, x_ji, r2)
                                else:
                                    psi = renormalised_density_difference(
                                        rhop[j] - rpi, gri, grad_rho[j], x_ji, r2, prm.kappa_psi
                                    )
                                if wp.static(DIFF == DIFFUSION_LES):
                                    nu_d_j = les_density_viscosity(prm.nu_delta_coef, norm_D[j], prm.nu_delta_max)
                                    dens_diff += delta_les_diffusion(les_delta_coefficient(nu_d_i, nu_d_j), psi, gW, V_j)
                                else:
                                    dens_diff += classical_delta_diffusion(prm.delta_h_c0, psi, gW, V_j)
                        # M1 pressure
                        cross = bool(False)
                        if wp.static(MULTI and WEIGHTED_INTERFACE):
                            cross = not same
                        if cross:  # a pair across the interface: Hu & Adams 2006 density-weighted pressure
                            force += pressure_force(density_weighted_pressure_sum(rho_i, pi, rho_j, p[j]), gW, V_j)
                        else:
                            pj = p[j]
                            if wp.static(MULTI):
                                if not fluid_j and ci != 0:
                                    pj = p_wall_other[j]  # the wall pressure extrapolated from this phase
                            if wp.static(SWITCH) and not fluid_j:
                                force += pressure_force(wall_pressure_sum(pi, pj), gW, V_j)
                            elif use_switch:
                                force += pressure_force(tensile_switch_pressure(p_own, pj), gW, V_j)
                            else:
                                force += pressure_force(plain_pressure_sum(p_own, pj), gW, V_j)
                        # viscous + Smagorinsky (free-slip walls are left out, docs/model.md#no-slip)
                        if wp.static(VISC):
                            if fluid_j or kj == WALL_NO_SLIP:
                                uv = uj
                                mu_ij = mu_i  # walls take the fluid particle's mu and mu^T
                                if wp.static(MULTI):
                                    if fluid_j:
                                        mu_ij = harmonic_mean(mu_i, prm.ph_mu[cj])
                                mu_t_ij = float(0.0)
                                if wp.static(SMAG):
                                    mu_t_ij = mu_t_i
                                    if fluid_j:
                                        mu_t_j = smagorinsky_viscosity(prm.mu_t_coef, norm_D[j])
                                        if wp.static(MULTI):
                                            mu_t_j = smagorinsky_viscosity(prm.ph_rho0[cj] * prm.smag_l2, norm_D[j])
                                        mu_t_ij = harmonic_mean(mu_t_i, mu_t_j)
                                if not fluid_j:
                                    uv = no_slip_wall_velocity(ui, uj, v_ext[j], wall_mirror[j], x_ji, prm.dx)
                                # fluid-wall pairs take the Morris form, for which the wall velocity above is built:
                                # with eq. (4) a no-slip plate goes unstable (Couette 457 U) and fluid under a lid's
                                # end is pulled along r_ij into the wall
                                # (docs/decisions/009-no-slip-wall-pairs-morris.md)
                                if wp.static(MORRIS) or not fluid_j:
                                    force += viscous_morris(mu_ij + mu_t_ij, uv - ui, x_ji, r2, gW, V_j)
                                else:
                                    force += viscous_smagorinsky(prm.K_visc, mu_ij, mu_t_ij, uv - ui, x_ji, r2, gW, V_j)
        dr = drho + dens_diff
        a = force / rho_i + prm.gravity
        drho_dt[i] = dr
        dv_dt[i] = a
        if i < reduce_stats:
            wp.atomic_max(stats, 0, wp.length(ui + dui))
            wp.atomic_max(stats, 1, wp.length(a))
            wp.atomic_max(stats, 2, (mu_i + mu_t_i) / rho_i)
            if wp.static(DIFF == DIFFUSION_LES):
                wp.atomic_max(stats, 3, nu_d_i)
            elif wp.static(DIFF == DIFFUSION_CLASSICAL or DIFF == DIFFUSION_MOLTENI):
                wp.atomic_max(stats, 3, prm.delta_h_c0)

    class Passes:
        pass

    P = Passes()
    P.cfg = cfg
    P.eos = eos
    P.walls = walls
    P.gradients = gradients
    P.free_surface = free_surface
    P.shift = shift
    P.mark_vicinity = mark_vicinity
    P.rhs = rhs
    return P
