"""ParticleState: the per-step structure-of-arrays state on the device, plus the solver's scratch arrays."""
from __future__ import annotations

import numpy as np
import warp as wp

from warp_sph.kernels.fields import Gradients, Particles
from warp_sph.kernels.open_boundary import MAX_PH, N_COUNT, N_MASS

ERR_RHO_RESET = [1.0e30, -1.0e30]  # err_rho before any out-of-bounds density


class ParticleState:
    """Device arrays of all particles (fluid first, then walls).

    Integrated fields: x (position), v (velocity), rhop (rho - rho0, float32 perturbation).
    Static per particle: mass, kind (0 fluid, 1 free-slip wall, 2 no-slip wall, 3 inlet, 4 outlet), phase.
    Per stage (derived): p (pressure), v_ext (wall velocity extrapolated for viscous/gradient terms).
    id: the particle's index in the ParticleSet.  The solver may reorder the arrays physically by grid cell
    (Solver.reorder); output is always given back in id order.
    """

    def __init__(self, pset, device, capacity=None):
        n = pset.n
        cap = max(n, int(capacity or n))
        self.n = n  # active particles: the first n slots (open boundaries change it between steps)
        self.capacity = cap
        self.device = device
        self.open = bool(pset.open_boundaries)

        def a(arr, dt):
            out = wp.zeros(cap, dtype=dt, device=device)
            if n:
                wp.copy(out, wp.array(np.ascontiguousarray(arr), dtype=dt, device=device), count=n)
            return out
        self.x = a(pset.x, wp.vec3)
        self.v = a(pset.v, wp.vec3)
        self.rhop = a(pset.rhop, float)
        self.mass = a(pset.mass, float)
        self.kind = a(pset.kind, wp.int32)
        self.phase = a(pset.phase, wp.int32)
        self.p = wp.zeros(cap, dtype=float, device=device)
        self.v_ext = a(pset.v, wp.vec3)
        wm = pset.wall_mirror if pset.wall_mirror is not None else np.zeros((n, 3), np.float32)
        self.wall_mirror = a(wm, wp.vec3)
        ids = pset.id if getattr(pset, "id", None) is not None else np.arange(n, dtype=np.int32)
        self.id = a(np.asarray(ids, np.int32), wp.int32)
        # the open boundary a buffer particle belongs to (-1 elsewhere); one slot when the scene has none
        if self.open:
            ob = pset.obid if pset.obid is not None else np.full(n, -1, np.int32)
            self.obid = a(np.asarray(ob, np.int32), wp.int32)
        else:
            self.obid = wp.zeros(1, dtype=wp.int32, device=device)

    def active(self, arr):
        """The first n entries of a per-particle array (a view)."""
        return arr if self.n == arr.shape[0] else arr[: self.n]

    def load(self, x, v, rhop):
        """Overwrite the integrated fields (arrays in the current particle order, see id)."""
        for dst, src, dt in ((self.x, x, wp.vec3), (self.v, v, wp.vec3), (self.rhop, rhop, float)):
            src = np.ascontiguousarray(src, np.float32)
            wp.copy(dst, wp.array(src, dtype=dt, device=self.device), count=len(src))

    def permuted(self):
        """Per-particle arrays that carry state across steps (all permuted together by a reorder)."""
        ints = [self.kind, self.phase, self.id] + ([self.obid] if self.open else [])
        return {"vec3": [self.x, self.v, self.wall_mirror], "float": [self.rhop, self.mass], "int": ints}

    def integrated(self):
        return (self.x, self.v, self.rhop)

    def arrays(self) -> Particles:
        """The per-particle arrays as the struct the pass launchers take (kernels/fields.py)."""
        pa = Particles()
        pa.x = self.x
        pa.v = self.v
        pa.v_ext = self.v_ext
        pa.rhop = self.rhop
        pa.mass = self.mass
        pa.p = self.p
        pa.kind = self.kind
        pa.phase = self.phase
        pa.wall_mirror = self.wall_mirror
        return pa


class Scratch:
    """Per-stage derived fields and RK storage (allocated once; no allocation in the step loop)."""

    def __init__(self, n, device, store_renormalisation=False, multiphase=False, open_boundaries=False,
                 sgs_sigma=False):
        z = lambda dt: wp.zeros(n, dtype=dt, device=device)  # noqa: E731
        # sum over the other phase of grad W V (interface direction for the PST); multiphase only
        self.other_dir = wp.zeros(n if multiphase else 1, dtype=wp.vec3, device=device)
        # wall pressure extrapolated from the phases >= 1 (phase 0's is ParticleState.p); multiphase only
        self.p_wall_other = wp.zeros(n if multiphase else 1, dtype=float, device=device)
        self.L = wp.zeros(n if store_renormalisation else 1, dtype=wp.mat33, device=device)  # L_i (diagnostic)
        # shifting scale near open-boundary buffers (kernels/open_boundary.py); open boundaries only
        self.shift_scale = wp.zeros(n if open_boundaries else 1, dtype=float, device=device)
        self.ob_counts = wp.zeros(N_COUNT, dtype=wp.int32, device=device)
        self.ob_masses = wp.zeros(N_MASS * MAX_PH, dtype=float, device=device)
        self.lam = z(float)
        self.nrm = z(wp.vec3)
        self.nrm_raw = z(wp.vec3)
        self.grad_rho = z(wp.vec3)
        self.norm_D = z(float)
        # the rate mu^T is made of: D_sigma of the sigma model, else ||D|| itself (the same array)
        self.sgs_rate = z(float) if sgs_sigma else self.norm_D
        self.du = z(wp.vec3)
        self.wall_dir = z(wp.vec3)
        self.nneigh = z(wp.int32)
        self.fs = z(wp.int32)
        self.drho_dt = z(float)
        self.dv_dt = z(wp.vec3)
        self.x0 = z(wp.vec3)
        self.v0 = z(wp.vec3)
        self.rhop0 = z(float)
        self.acc_x = z(wp.vec3)
        self.acc_v = z(wp.vec3)
        self.acc_r = z(float)
        self.stats = wp.zeros(4, dtype=float, device=device)
        self.dt = wp.zeros(1, dtype=float, device=device)
        self.dt_limits = wp.zeros(4, dtype=float, device=device)
        self.time = wp.zeros(1, dtype=wp.float64, device=device)
        self.t_target = wp.zeros(1, dtype=wp.float64, device=device)  # the next output time (steps never pass it)
        self.perm = wp.zeros(n, dtype=wp.int32, device=device)  # reorder permutation
        self.perm_tmp = wp.zeros(n, dtype=wp.int32, device=device)
        self.step = wp.zeros(1, dtype=wp.int32, device=device)
        self.err_count = wp.zeros(3, dtype=wp.int32, device=device)
        self.err_index = wp.full(3, 2**31 - 1, dtype=wp.int32, device=device)  # smallest particle id per error
        self.err_rho = wp.array(ERR_RHO_RESET, dtype=float, device=device)  # out-of-bounds rho/rho0 range

    def gradients(self) -> Gradients:
        """The fields of the gradients pass as the struct the pass launchers take (kernels/fields.py)."""
        g = Gradients()
        g.lam = self.lam
        g.nrm = self.nrm
        g.nrm_raw = self.nrm_raw
        g.L = self.L
        g.grad_rho = self.grad_rho
        g.norm_D = self.norm_D
        g.sgs_rate = self.sgs_rate
        g.du = self.du
        g.wall_dir = self.wall_dir
        g.other_dir = self.other_dir
        g.nneigh = self.nneigh
        return g
