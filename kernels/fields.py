"""The typed structs the pass launchers take: the particle arrays, and the fields the gradients pass hands on.

Both are filled once per solver (warp_sph/state.py: ParticleState.arrays, Scratch.gradients); the arrays keep their
addresses for the life of the solver (a reorder copies in place), so the structs stay valid, also inside a captured
CUDA graph.
"""
import warp as wp

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})


@wp.struct
class Particles:
    """Per-particle arrays of ParticleState (fluid first, then walls; the first n slots are active)."""

    x: wp.array(dtype=wp.vec3)  # position
    v: wp.array(dtype=wp.vec3)  # velocity (walls: prescribed wall velocity)
    v_ext: wp.array(dtype=wp.vec3)  # walls: the velocity extrapolated by the walls pass (docs/model.md#walls)
    rhop: wp.array(dtype=float)  # rho - rho0 of the particle's phase
    mass: wp.array(dtype=float)
    p: wp.array(dtype=float)  # pressure (eos for fluid and buffer particles, walls pass for walls)
    kind: wp.array(dtype=wp.int32)  # kernels/enums.py Kind
    phase: wp.array(dtype=wp.int32)  # phase id (walls carry phase 0)
    wall_mirror: wp.array(dtype=wp.vec3)  # walls: offset to the image through the wall surface (0: none known)


@wp.struct
class Gradients:
    """What the gradients pass writes for the later passes of the stage (free surface, shift, rhs) and the output."""

    lam: wp.array(dtype=float)  # lambda_i, smallest eigenvalue of M_i (docs/model.md#operators)
    nrm: wp.array(dtype=wp.vec3)  # Marrone normal -L_i sum grad W V_j, normalised (docs/model.md#free-surface)
    nrm_raw: wp.array(dtype=wp.vec3)  # kernel-truncation direction -sum grad W V_j, normalised
    L: wp.array(dtype=wp.mat33)  # L_i = M_i^-1 (written only with PassConfig.store_renormalisation)
    grad_rho: wp.array(dtype=wp.vec3)  # <grad rho>^L (docs/model.md#operators)
    norm_D: wp.array(dtype=float)  # ||D|| of the renormalised velocity gradient
    sgs_rate: wp.array(dtype=float)  # the rate mu^T is made of (||D||, or D_sigma with the sigma model)
    du: wp.array(dtype=wp.vec3)  # shifting velocity: raw du* here, then modified by the shift pass
    wall_dir: wp.array(dtype=wp.vec3)  # sum over wall neighbours of grad W V_j (points towards the walls)
    other_dir: wp.array(dtype=wp.vec3)  # multiphase: the same over the other phase (points towards the interface)
    nneigh: wp.array(dtype=wp.int32)  # neighbours within R
