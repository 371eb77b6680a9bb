"""Open boundaries (docs/open-boundaries.md): buffer particles, their per-stage update and the conversions
between kinds with a changing particle count.

Each boundary is an axis-aligned plane with a buffer of `length` on one side:
* inlet: the buffer lies upstream of the plane (against the flow direction `normal`); inlet particles move rigidly
  with their prescribed velocity, are not integrated, and act as fluid neighbours (u = U_in, du = 0, p = p_in);
* outlet: the buffer lies downstream of the plane (along `normal`, out of the domain); outlet particles take the
  velocity Shepard-extrapolated from the fluid at their mirror image through the plane and the prescribed pressure
  (constant, or hydrostatic below a level), get no forces and no shifting, and are deleted past the buffer.
The conversions run between steps (at the host checks): an inlet particle past the plane becomes fluid and spawns a
new inlet particle one buffer length upstream (appended at index n + k, k from an atomic counter; capacity
checked); a fluid particle past an outlet plane becomes an outlet particle; an outlet particle past the buffer
becomes DEAD and is removed by the compaction (a stable partition with a device prefix sum).
"""
import warp as wp

from .enums import BoundaryKind, Kind
from .eos import tait_density_perturbation
from .kernel_fn import wendland_c2
from .params import FLUID, INLET, OUTLET, SPHParams, outside_domain

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})

DEAD = wp.constant(int(Kind.DEAD))
OB_INLET = wp.constant(int(BoundaryKind.INLET))
OB_OUTLET = wp.constant(int(BoundaryKind.OUTLET))

# counters (int): 0 spawned, 1 inlet -> fluid, 2 fluid -> outlet, 3 outlet -> fluid, 4 deleted, 5 fluid after,
# 6 fluid that left the domain box (deleted and counted as outflow: docs/open-boundaries.md#leaving-the-domain)
N_COUNT = 7
# masses (float, this batch) per phase, at slot * MAX_PH + phase: slot 0 in (inlet -> fluid), 1 out (fluid -> outlet
# or past the box), 2 back (outlet -> fluid), 3 deleted
N_MASS = 4
MAX_PH = 4  # phase ids 0..3 (warp_sph.model.MAX_PHASES)


@wp.struct
class OpenBoundaries:
    count: int
    kind: wp.array(dtype=wp.int32)  # OB_INLET or OB_OUTLET
    origin: wp.array(dtype=wp.vec3)  # a point of the plane
    normal: wp.array(dtype=wp.vec3)  # unit flow direction (inlet: into the domain; outlet: out of it)
    lo: wp.array(dtype=wp.vec3)  # lateral extent of the section (the normal axis is unbounded)
    hi: wp.array(dtype=wp.vec3)
    length: wp.array(dtype=float)  # buffer thickness L_b
    p_ref: wp.array(dtype=float)  # outlet: constant pressure part
    hydrostatic: wp.array(dtype=wp.int32)  # outlet: + rho0 g.(x - level), clamped at >= 0
    level: wp.array(dtype=wp.vec3)  # outlet: a point of the hydrostatic level
    core_lo: wp.array(dtype=wp.vec3)  # inlet: sites in this box get core_phase (air with air_fraction)
    core_hi: wp.array(dtype=wp.vec3)
    core_phase: wp.array(dtype=wp.int32)
    frame_phase: wp.array(dtype=wp.int32)  # inlet sites outside the core box
    air_phase: wp.array(dtype=wp.int32)
    air_fraction: wp.array(dtype=float)
    seed: wp.array(dtype=wp.int32)
    mass_ph: wp.array(dtype=wp.vec4)  # inlet: particle mass rho(p_in) dx^n per phase
    rhop_ph: wp.array(dtype=wp.vec4)  # inlet: rho(p_in) - rho0 per phase


@wp.func
def plane_distance(x: wp.vec3, ob: OpenBoundaries, b: int):
    """Signed distance of x from the plane of boundary b along its flow direction."""
    return wp.dot(x - ob.origin[b], ob.normal[b])


@wp.func
def in_box(x: wp.vec3, lo: wp.vec3, hi: wp.vec3):
    return x[0] >= lo[0] and x[0] <= hi[0] and x[1] >= lo[1] and x[1] <= hi[1] and x[2] >= lo[2] and x[2] <= hi[2]


@wp.func
def in_section(x: wp.vec3, ob: OpenBoundaries, b: int):
    return in_box(x, ob.lo[b], ob.hi[b])


@wp.func
def outlet_pressure(x: wp.vec3, rho0: float, ob: OpenBoundaries, b: int, prm: SPHParams):
    # docs/open-boundaries.md#outlet: p = rho_w g (H_P - z) below the level, 0 above (+ a constant part)
    p = ob.p_ref[b]
    if ob.hydrostatic[b] != 0:
        p = p + wp.max(rho0 * wp.dot(prm.gravity, x - ob.level[b]), 0.0)
    return p


@wp.func
def open_boundary_shift_ramp(x: wp.vec3, ob: OpenBoundaries, R: float):
    """Shifting scale near the buffers: 0 within one support of a boundary plane, linear to 1 over the next."""
    s = float(1.0)
    for b in range(ob.count):
        if in_section(x, ob, b):
            d = wp.abs(plane_distance(x, ob, b))
            s = wp.min(s, wp.clamp((d - R) / R, 0.0, 1.0))
    return s


@wp.kernel
def ob_stage(
    grid: wp.uint64,
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    v_ext: wp.array(dtype=wp.vec3),
    rhop: wp.array(dtype=float),
    kind: wp.array(dtype=wp.int32),
    phase: wp.array(dtype=wp.int32),
    mass: wp.array(dtype=float),
    obid: wp.array(dtype=wp.int32),
    prm: SPHParams,
    ob: OpenBoundaries,
    shift_scale: wp.array(dtype=float),
):
    """Per stage, after the grid build: outlet velocity and density (docs/open-boundaries.md#outlet), fluid shifting
    ramp near the buffers (docs/open-boundaries.md#shifting-ramp)."""
    i = wp.tid()
    k = kind[i]
    xi = x[i]
    if k == FLUID:
        shift_scale[i] = open_boundary_shift_ramp(xi, ob, prm.R)
        return
    if k == INLET:
        v_ext[i] = v[i]  # read as the particle's velocity by passes that treat non-fluid neighbours as walls
        return
    if k != OUTLET:
        return
    b = obid[i]
    nb = ob.normal[b]
    s = plane_distance(xi, ob, b)
    xm = xi - (2.0 * s) * nb  # mirror image through the outlet plane, inside the fluid
    q = wp.hash_grid_query(grid, xm, prm.R)
    j = int(0)
    sw = float(0.0)
    su = wp.vec3(0.0)
    while wp.hash_grid_query_next(q, j):
        if kind[j] == FLUID:
            r = wp.length(x[j] - xm)
            if r < prm.R:
                c = phase[j]
                W = wendland_c2(r, prm.h, prm.alpha) * mass[j] / (prm.ph_rho0[c] + rhop[j])
                sw += W
                su += v[j] * W
    # Shepard extrapolation (zeroth order, TrixiParticles' ZerothOrderMirroring); keep u where the fluid is gone
    if sw > 0.05:
        v[i] = su / sw
    v_ext[i] = v[i]
    c = phase[i]
    p_out = outlet_pressure(xi, prm.ph_rho0[c], ob, b, prm)
    rhop[i] = tait_density_perturbation(p_out, prm.ph_rho0[c], prm.ph_c0[c], prm.ph_gamma[c])


@wp.func
def inlet_site_phase(x: wp.vec3, ob: OpenBoundaries, b: int, pid: int):
    """Phase of a new inlet particle: the core (water) with a seeded random air fraction, the frame outside."""
    if not in_box(x, ob.core_lo[b], ob.core_hi[b]):
        return ob.frame_phase[b]
    ph = ob.core_phase[b]
    if ob.air_fraction[b] > 0.0:
        st = wp.rand_init(ob.seed[b], pid)
        if wp.randf(st) < ob.air_fraction[b]:
            ph = ob.air_phase[b]
    return ph


@wp.kernel
def ob_convert(
    n: int,
    capacity: int,
    id_base: int,
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    rhop: wp.array(dtype=float),
    mass: wp.array(dtype=float),
    kind: wp.array(dtype=wp.int32),
    phase: wp.array(dtype=wp.int32),
    pid: wp.array(dtype=wp.int32),
    obid: wp.array(dtype=wp.int32),
    wall_mirror: wp.array(dtype=wp.vec3),
    ob: OpenBoundaries,
    prm: SPHParams,
    counts: wp.array(dtype=wp.int32),
    masses: wp.array(dtype=float),
):
    """Between steps (launched over the n active particles): the kind conversions of docs/open-boundaries.md and the
    spawning of inlet particles at n + k.  counts/masses are zeroed by the caller before the launch."""
    i = wp.tid()
    k = kind[i]
    xi = x[i]
    if k == INLET:
        b = obid[i]
        if plane_distance(xi, ob, b) >= 0.0:
            kind[i] = FLUID  # keeps m, rho, u (docs/open-boundaries.md#inlet)
            wp.atomic_add(counts, 1, 1)
            wp.atomic_add(masses, 0 * MAX_PH + phase[i], mass[i])
            wp.atomic_add(counts, 5, 1)
            slot = wp.atomic_add(counts, 0, 1)
            dst = n + slot
            if dst < capacity:
                xn = xi - ob.length[b] * ob.normal[b]
                new_id = id_base + slot
                c = inlet_site_phase(xn, ob, b, new_id)
                x[dst] = xn
                v[dst] = v[i]  # the profile depends on the lateral position only: the lattice line moves rigidly
                rhop[dst] = ob.rhop_ph[b][c]
                mass[dst] = ob.mass_ph[b][c]
                kind[dst] = INLET
                phase[dst] = c
                pid[dst] = new_id
                obid[dst] = b
                wall_mirror[dst] = wp.vec3(0.0)
        return
    if k == FLUID:
        if outside_domain(xi, prm):  # a splash past the box: outflow through the open domain
            kind[i] = DEAD
            wp.atomic_add(counts, 6, 1)
            wp.atomic_add(counts, 4, 1)
            wp.atomic_add(masses, 1 * MAX_PH + phase[i], mass[i])
            wp.atomic_add(masses, 3 * MAX_PH + phase[i], mass[i])
            return
        for b in range(ob.count):
            if ob.kind[b] == OB_OUTLET:
                if kind[i] == FLUID:
                    if plane_distance(xi, ob, b) > 0.0 and in_section(xi, ob, b):
                        kind[i] = OUTLET
                        obid[i] = b
                        wp.atomic_add(counts, 2, 1)
                        wp.atomic_add(masses, 1 * MAX_PH + phase[i], mass[i])
        if kind[i] == FLUID:
            wp.atomic_add(counts, 5, 1)
        return
    if k == OUTLET:
        b = obid[i]
        s = plane_distance(xi, ob, b)
        if s > ob.length[b] or not in_section(xi, ob, b):
            kind[i] = DEAD
            wp.atomic_add(counts, 4, 1)
            wp.atomic_add(masses, 3 * MAX_PH + phase[i], mass[i])
        elif s < 0.0:  # came back through the plane: fluid again
            kind[i] = FLUID
            wp.atomic_add(counts, 3, 1)
            wp.atomic_add(masses, 2 * MAX_PH + phase[i], mass[i])
            wp.atomic_add(counts, 5, 1)


@wp.kernel
def alive_flags(kind: wp.array(dtype=wp.int32), flags: wp.array(dtype=wp.int32)):
    k = wp.tid()
    flags[k] = wp.where(kind[k] == DEAD, 0, 1)


@wp.kernel
def compact_order(flags: wp.array(dtype=wp.int32), pos: wp.array(dtype=wp.int32), perm: wp.array(dtype=wp.int32)):
    # stable compaction: perm[pos[k]] = k for the live particles (pos = exclusive scan of flags)
    k = wp.tid()
    if flags[k] != 0:
        perm[pos[k]] = k
