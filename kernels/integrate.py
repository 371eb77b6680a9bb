"""Explicit time integration on the device (docs/model.md#time-integration): RK stage updates, the adaptive time step
computed on the device from maxima reduced in the RHS pass, periodic wrapping and blow-up checks.  No host
synchronisation."""
import warp as wp

from .params import FLUID, INLET, SPHParams, outside_domain

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})

ERR_NAN = wp.constant(0)
ERR_DENSITY = wp.constant(1)
ERR_DOMAIN = wp.constant(2)
N_ERR = 3
ERR_NAMES = ("NaN or infinite value", "density ratio out of bounds", "particle left the domain")
# an output time counts as reached when less than this fraction of a step is left: a fixed float32 dt summed in float64
# misses the target by ~1e-9 s after a hundred steps, and 1e-6 of the step took one more (sliver) step per output
TARGET_TOL = 1.0e-4
_TARGET_TOL = wp.constant(TARGET_TOL)


@wp.func
def wrap_periodic(x: wp.vec3, prm: SPHParams):
    # docs/model.md#periodic: positions wrapped into the box along periodic axes
    y = x
    for a in range(3):
        L = prm.period[a]
        if L > 0.0:
            t = y[a] - prm.box_lo[a]
            t = t - L * wp.floor(t / L)
            if t >= L:
                t = t - L
            y[a] = prm.box_lo[a] + t
    return y


@wp.kernel
def rk_stage(
    kind: wp.array(dtype=wp.int32),
    du: wp.array(dtype=wp.vec3),
    drho_dt: wp.array(dtype=float),
    dv_dt: wp.array(dtype=wp.vec3),
    dt_arr: wp.array(dtype=float),
    first: int,
    w_acc: float,
    c_next: float,
    prm: SPHParams,
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    rhop: wp.array(dtype=float),
    x0: wp.array(dtype=wp.vec3),
    v0: wp.array(dtype=wp.vec3),
    rhop0: wp.array(dtype=float),
    acc_x: wp.array(dtype=wp.vec3),
    acc_v: wp.array(dtype=wp.vec3),
    acc_r: wp.array(dtype=float),
):
    """Intermediate stage: acc += w k_s;  y_s+1 = y0 + c dt k_s.  On the first stage y0 <- y."""
    i = wp.tid()
    k = kind[i]
    if k != FLUID:
        if k >= INLET:  # open-boundary buffer particles move with their prescribed velocity (docs/open-boundaries.md)
            if first != 0:
                x0[i] = x[i]
            x[i] = x0[i] + v[i] * (c_next * dt_arr[0])
        return
    kx = v[i] + du[i]
    kv = dv_dt[i]
    kr = drho_dt[i]
    if first != 0:
        x0[i] = x[i]
        v0[i] = v[i]
        rhop0[i] = rhop[i]
        acc_x[i] = kx * w_acc
        acc_v[i] = kv * w_acc
        acc_r[i] = kr * w_acc
    else:
        acc_x[i] = acc_x[i] + kx * w_acc
        acc_v[i] = acc_v[i] + kv * w_acc
        acc_r[i] = acc_r[i] + kr * w_acc
    h = c_next * dt_arr[0]
    x[i] = wrap_periodic(x0[i] + kx * h, prm)
    v[i] = v0[i] + kv * h
    rhop[i] = rhop0[i] + kr * h


@wp.kernel
def rk_final(
    kind: wp.array(dtype=wp.int32),
    phase: wp.array(dtype=wp.int32),
    du: wp.array(dtype=wp.vec3),
    drho_dt: wp.array(dtype=float),
    dv_dt: wp.array(dtype=wp.vec3),
    dt_arr: wp.array(dtype=float),
    single_stage: int,
    w_acc: float,
    prm: SPHParams,
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    rhop: wp.array(dtype=float),
    x0: wp.array(dtype=wp.vec3),
    v0: wp.array(dtype=wp.vec3),
    rhop0: wp.array(dtype=float),
    acc_x: wp.array(dtype=wp.vec3),
    acc_v: wp.array(dtype=wp.vec3),
    acc_r: wp.array(dtype=float),
    pid: wp.array(dtype=wp.int32),
    err_count: wp.array(dtype=wp.int32),
    err_index: wp.array(dtype=wp.int32),
    err_rho: wp.array(dtype=float),
):
    """Last stage: y = y0 + dt (acc + w k_last), then wrap and check for blow-up (docs/model.md#stage, step 8).
    err_index keeps the smallest particle *id* per error (array indices go stale when the arrays are reordered before
    the host reads them); err_rho the smallest and largest out-of-bounds rho/rho0_chi."""
    i = wp.tid()
    k = kind[i]
    if k != FLUID:
        if k >= INLET:  # buffer particles: not integrated, they move with their velocity
            if single_stage != 0:
                x[i] = x[i] + v[i] * dt_arr[0]
            else:
                x[i] = x0[i] + v[i] * dt_arr[0]
        return
    kx = v[i] + du[i]
    kv = dv_dt[i]
    kr = drho_dt[i]
    dt = dt_arr[0]
    if single_stage != 0:  # forward Euler (one-stage schemes)
        xn = x[i] + kx * dt
        vn = v[i] + kv * dt
        rn = rhop[i] + kr * dt
    else:
        xn = x0[i] + (acc_x[i] + kx * w_acc) * dt
        vn = v0[i] + (acc_v[i] + kv * w_acc) * dt
        rn = rhop0[i] + (acc_r[i] + kr * w_acc) * dt
    xn = wrap_periodic(xn, prm)
    x[i] = xn
    v[i] = vn
    rhop[i] = rn
    s = xn[0] + xn[1] + xn[2] + vn[0] + vn[1] + vn[2] + rn
    if not wp.isfinite(s):
        wp.atomic_add(err_count, ERR_NAN, 1)
        wp.atomic_min(err_index, ERR_NAN, pid[i])
    else:
        ratio = 1.0 + rn / prm.ph_rho0[phase[i]]  # the particle's own phase
        if ratio < prm.rho_ratio_min or ratio > prm.ph_rho_ratio_max[phase[i]]:
            wp.atomic_add(err_count, ERR_DENSITY, 1)
            wp.atomic_min(err_index, ERR_DENSITY, pid[i])
            wp.atomic_min(err_rho, 0, ratio)
            wp.atomic_max(err_rho, 1, ratio)
        # with open boundaries fluid past the box is outflow, removed at the next open-boundary update
        if prm.open_domain == 0 and outside_domain(xn, prm):
            wp.atomic_add(err_count, ERR_DOMAIN, 1)
            wp.atomic_min(err_index, ERR_DOMAIN, pid[i])


@wp.kernel
def compute_dt(
    stats: wp.array(dtype=float),
    prm: SPHParams,
    dt_fixed: float,
    dt_max: float,
    t_target: wp.array(dtype=wp.float64),
    time: wp.array(dtype=wp.float64),
    dt_arr: wp.array(dtype=float),
    dt_limits: wp.array(dtype=float),
):
    """Adaptive Delta t (docs/model.md#time-step): acoustic, force, viscous and delta-diffusion limits; clamped to hit
    t_target."""
    h = prm.h
    dt_ac = prm.cfl_ac * h / (prm.c0_max + stats[0])  # fastest phase (docs/model.md#time-step)
    dt_f = float(1.0e30)
    if stats[1] > 0.0:
        dt_f = prm.cfl_force * wp.sqrt(h / stats[1])
    dt_v = float(1.0e30)
    if stats[2] > 0.0:
        dt_v = prm.cfl_visc * h * h / stats[2]
    dt_d = float(1.0e30)
    if stats[3] > 0.0:
        dt_d = prm.cfl_delta * h * h / stats[3]
    dt = wp.min(wp.min(dt_ac, dt_f), wp.min(dt_v, dt_d))
    if dt_fixed > 0.0:
        dt = dt_fixed
    dt = wp.min(dt, dt_max)
    dt_limits[0] = dt_ac
    dt_limits[1] = dt_f
    dt_limits[2] = dt_v
    dt_limits[3] = dt_d
    remaining = t_target[0] - time[0]
    if remaining <= wp.float64(_TARGET_TOL) * wp.float64(dt):
        dt = 0.0  # target reached: further steps of the batch are no-ops
    elif wp.float64(dt) > remaining:
        dt = float(remaining)
    dt_arr[0] = dt
    for k in range(4):
        stats[k] = 0.0


@wp.kernel
def advance_time(dt_arr: wp.array(dtype=float), time: wp.array(dtype=wp.float64), step: wp.array(dtype=wp.int32)):
    dt = dt_arr[0]
    if dt > 0.0:
        time[0] = time[0] + wp.float64(dt)
        step[0] = step[0] + 1
