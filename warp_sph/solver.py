"""Solver: advances a ParticleState by one explicit step (docs/model.md#time-integration, #stage).  Reads only the
Model; owns no host state beyond launch bookkeeping.  One step = per stage: grid build, EOS, walls, gradients, [free
surface, shift], RHS, RK update; the time step is computed on the device after the first RHS (no host
synchronisation in the step)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import warp as wp

from warp_sph.kernels import integrate, reorder
from warp_sph.kernels import open_boundary as obk
from warp_sph.kernels.eos import launch_eos
from warp_sph.kernels.free_surface import launch_free_surface
from warp_sph.kernels.gradients import launch_gradients
from warp_sph.kernels.kernel_fn import wendland_c2_alpha, wendland_c2_value
from warp_sph.kernels.neighbours import Neighbours
from warp_sph.kernels.params import SPHParams
from warp_sph.kernels.pass_config import (
    DIFFUSION_CLASSICAL,
    DIFFUSION_LES,
    DIFFUSION_MOLTENI,
    DIFFUSION_NONE,
    PassConfig,
)
from warp_sph.kernels.passes import build_passes
from warp_sph.kernels.rhs import launch_rhs
from warp_sph.kernels.vicinity import launch_shift
from warp_sph.kernels.walls import launch_walls

from .errors import CapacityError, ConfigError
from .neighbour_grid import NeighbourGrid, NeighbourList, default_max_neighbours
from .open_boundary_setup import device_struct
from .resolve import background_pressure, resolve, upper_density_bounds
from .state import ParticleState, Scratch

# low-storage explicit RK tables: per intermediate stage (w_acc, c_next), then the final weight
RK_TABLES = {
    "rk4": ([(1.0 / 6.0, 0.5), (1.0 / 3.0, 0.5), (1.0 / 3.0, 1.0)], 1.0 / 6.0),
    "rk2": ([(0.0, 0.5)], 1.0),  # explicit midpoint
    "euler": ([], 1.0),
}


def pass_config(pset) -> PassConfig:
    m = pset.model
    diff = {"les": DIFFUSION_LES, "classical": DIFFUSION_CLASSICAL, "molteni": DIFFUSION_MOLTENI,
            "none": DIFFUSION_NONE}[m.density_diffusion]
    return PassConfig(
        dim=pset.dim,
        periodic=bool(np.any(pset.period > 0)),
        diffusion=diff,
        viscous=any(c[3] > 0.0 for c in m.phase_constants()),
        smagorinsky=m.sgs_constant() > 0.0,
        sgs_sigma=m.sgs_model == "sigma",
        tensile_switch=m.tensile_switch,
        surface_plus=m.surface_pressure == "plus",
        surface_band_detected=m.surface_band != "lambda",  # "auto" falls back where no detection runs (kernels/rhs.py)
        pst=m.shifting != "none",
        free_surface=m.free_surface,
        shifting_terms=m.shifting_terms,
        shifting_c2=m.shifting_c2,
        shifting_m3=m.shifting_m3,
        renormalise_gradients=m.renormalise_velocity_gradient,
        viscous_morris=m.viscous_operator == "morris",
        surface_shift_zero=m.shifting_surface == "zero",
        multiphase=m.n_phases > 1,
        interface_pressure_weighted=m.interface_pressure == "weighted",
        interface_pressure_impedance=m.interface_pressure == "impedance",
        switch_further_phases=switch_further_phases(m),
        open_boundaries=bool(pset.open_boundaries),
    )


def switch_further_phases(m) -> bool:
    """Model.tensile_switch_phases: "all" = the switch p_j + |p_i| in every phase (the seed), "first" = in phase 0
    only, the further phases take the plain sum p_j + p_i; "auto" = "first" under interface_pressure "impedance"
    (docs/multiphase-step.md: the two-layer tank's air sits at p ~ 0, where the switch's one-sided pairs kick an air
    particle by ~|p| / (rho_a h) ~ g and push it through the side wall at the contact line), else "all"."""
    mode = m.tensile_switch_phases
    if mode == "auto":
        mode = "first" if m.interface_pressure == "impedance" else "all"
    return mode == "all"


def make_params(pset) -> SPHParams:
    m = pset.model
    dim, dx, h = pset.dim, pset.dx, pset.h
    R = 2.0 * h
    alpha = wendland_c2_alpha(dim, h)
    l = m.les_length if m.les_length is not None else R
    prm = SPHParams()
    prm.h = h
    prm.R = R
    prm.alpha = alpha
    prm.dx = dx
    prm.W_dx = wendland_c2_value(dx, h, alpha)
    prm.rho0 = m.rho0
    prm.c0 = m.c0
    prm.gamma = m.gamma
    prm.mu = m.mu
    prm.gravity = wp.vec3(*[float(g) for g in pset.gravity])
    # the readings of nu^delta: l_delta and the cap (docs/decisions/001-nu-delta-cap.md)
    l_delta = m.delta_length_dx * dx if m.delta_length_dx is not None else l
    prm.nu_delta_coef = (m.C_delta * l_delta) ** 2
    prm.nu_delta_max = m.delta_cap * h * m.c0 if m.delta_cap is not None else 1.0e30  # 1e30 = no cap
    prm.sgs_mu_coef = m.rho0 * (m.sgs_constant() * l) ** 2
    prm.delta_h_c0 = m.delta * h * m.c0
    prm.kappa_psi = m.kappa_psi
    prm.K_visc = 2.0 * (dim + 2)
    prm.pst_coef = 2.0 * h * m.U_max
    prm.R_pst = m.R_pst
    prm.n_pst = m.n_pst
    prm.du_max = 0.5 * m.U_max
    prm.lam_fs = m.lambda_surface
    prm.lam_cand = m.lambda_candidate
    prm.lam_splash = m.lambda_splash
    # a full stencil holds ~ pi R^2/dx^2 (2D) or 4/3 pi R^3/dx^3 (3D) neighbours; below 10% of it: splash
    full = math.pi * (R / dx) ** 2 if dim == 2 else 4.0 / 3.0 * math.pi * (R / dx) ** 3
    prm.n_min_neigh = int(0.1 * full)
    prm.period = wp.vec3(*[float(p) for p in pset.period])
    prm.box_lo = wp.vec3(*[float(p) for p in pset.domain_lo])
    prm.box_hi = wp.vec3(*[float(p) for p in pset.domain_hi])
    prm.open_domain = int(bool(pset.open_boundaries))
    prm.p_bg = background_pressure(m, pset)
    prm.rho_ratio_min = float(m.rho_ratio_bounds[0])
    prm.rho_ratio_max = float(m.rho_ratio_bounds[1])
    prm.ph_rho_ratio_max = wp.vec4(*(upper_density_bounds(m) + [1.0e30] * (4 - m.n_phases)))
    prm.p_wall_min = -1.0e30 if m.wall_pressure_min is None else float(m.wall_pressure_min)
    prm.cfl_ac = m.cfl_acoustic
    prm.cfl_force = m.cfl_force
    prm.cfl_visc = m.cfl_visc
    prm.cfl_delta = m.cfl_delta
    consts = m.phase_constants() + [(m.rho0, m.c0, m.gamma, m.mu)] * (4 - m.n_phases)
    prm.ph_rho0 = wp.vec4(*[float(c[0]) for c in consts])
    prm.ph_c0 = wp.vec4(*[float(c[1]) for c in consts])
    prm.ph_gamma = wp.vec4(*[float(c[2]) for c in consts])
    prm.ph_mu = wp.vec4(*[float(c[3]) for c in consts])
    prm.c0_max = resolve(m, pset).acoustic_speed  # the acoustic limit's signal speed (resolve.py)
    prm.sgs_l2 = (m.sgs_constant() * l) ** 2
    prm.eps_int = m.interface_epsilon
    return prm


class Solver:
    """Owns the kernels (compiled for the model's switches), the neighbour grid and the scratch arrays."""

    def __init__(self, pset, device, surface_scatter=True, store_renormalisation=False, grid_cell_factor=1.0,
                 block_dim=None, capacity=None, neighbour_list=False, verlet_skin=0.1, max_neighbours=None,
                 verlet_skip_grid=False):
        self.pset = pset
        self.model = pset.model
        self.device = device
        self.prm = make_params(pset)
        R = float(self.prm.R)
        skin = float(verlet_skin) * R
        self.list_note = None  # why a requested neighbour list is not used
        use_list = bool(neighbour_list)
        if use_list and np.any((pset.period > 0) & (pset.period <= 2.0 * (R + skin) * 1.001)):
            # the list stores no image: the nearest image of x_j - x_i must be the only one within R + s
            use_list = False
            self.list_note = (f"a period of {pset.period.tolist()} is not above 2 (R + s) = {2 * (R + skin):.4g}: "
                              "the hash-grid path runs instead of the Verlet list")
        self.cfg = dataclasses.replace(pass_config(pset), surface_scatter=bool(surface_scatter),
                                       store_renormalisation=bool(store_renormalisation), neighbour_list=use_list)
        self.passes = build_passes(self.cfg)
        self.has_walls = pset.n_wall > 0
        self.open = bool(pset.open_boundaries)
        if capacity is None:
            capacity = pset.capacity
        if capacity is None and self.open:
            capacity = int(1.5 * pset.n) + 1024
        if capacity is not None and not (isinstance(capacity, (int, np.integer)) and 0 < capacity < 2**31):
            raise ConfigError(f"capacity must be a whole number of particle slots between 1 and 2**31 - 1 (int32 "
                              f"particle ids), got {capacity!r}")
        if capacity is not None and capacity < pset.n:
            raise ConfigError(f"capacity {capacity} is below the {pset.n} particles of the scene")
        self.state = ParticleState(pset, device, capacity)
        self.capacity = self.state.capacity
        self.scratch = Scratch(self.capacity, device, store_renormalisation, multiphase=self.cfg.multiphase,
                               open_boundaries=self.open, sgs_sigma=self.cfg.sgs_sigma)
        self.particles = self.state.arrays()  # the typed structs the pass launchers take (kernels/fields.py)
        self.grads = self.scratch.gradients()
        self.grid = NeighbourGrid(pset.domain_lo, pset.domain_hi, self.prm.R, pset.dim, self.capacity, device,
                                  cell_factor=grid_cell_factor)
        self.nlist = None
        self.nb = Neighbours()
        self.nb.grid = self.grid.id
        if use_list:
            if max_neighbours is None:
                max_neighbours = default_max_neighbours(pset.dim, (R + skin) / pset.dx)
            self.nlist = NeighbourList(pset.dim, self.cfg.periodic, R, skin, max_neighbours, self.capacity, device)
            self.nb.idx = self.nlist.idx
            self.nb.count = self.nlist.count
        # the hash grid only when the list is rebuilt (wp.capture_if; experimental, not with open boundaries, whose
        # stage kernel queries the grid)
        self.skip_grid = bool(verlet_skip_grid) and self.nlist is not None and not pset.open_boundaries
        self.ob = device_struct(pset.open_boundaries, self.model, pset.dx, pset.dim, pset.gravity, device)
        ids = self.state.id.numpy()[: pset.n]
        self.next_id = int(ids.max()) + 1 if len(ids) else 0  # ids of spawned particles continue from here
        self.stages, self.w_final = RK_TABLES[self.model.integrator]
        self.dt_fixed = float(self.model.dt or 0.0)
        self.dt_max = float(self.model.dt_max or 1.0e30)
        self.block_dim = 128 if block_dim is None else int(block_dim)  # heavy passes: 128 beat 256 by 7% on an H100
        self.use_graph = False  # set by the Simulation (CUDA only)
        # domain decomposition (warp_sph/parallel/halo.py): ghost refresh after every RK stage, migration after every
        # step, global dt limits; None on one process.  stats_count: only the first stats_count particles (the owned
        # ones) enter the dt maxima (None: all)
        self.halo = None
        self.stats_count = None
        self._graph_n = None
        self._graph = None

    @property
    def n(self):
        """Active particles (the first n slots of every array)."""
        return self.state.n

    # ------------------------------------------------------------------ the passes of one stage (docs/model.md#stage)
    def launch_grid(self):
        self.grid.build(self.state.active(self.state.x))

    def launch_neighbours(self):
        """The hash grid of the current positions, and (list path) the Verlet list where it must be rebuilt."""
        if self.nlist is None:
            self.launch_grid()
            return
        st, nl = self.state, self.nlist
        if self.skip_grid:
            wp.launch(nl._nk.verlet_displacement_check, self.n, [st.x, nl.x_ref, (0.5 * nl.skin) ** 2, nl.flag],
                      device=self.device)
            wp.capture_if(nl.flag, on_true=self._rebuild_grid_and_list)
            wp.launch(nl._nk.verlet_flag_reset, 1, [nl.flag, nl.builds], device=self.device)
        else:
            self.launch_grid()
            nl.build(self.grid.id, st.x, st.kind, self.prm, self.n)

    def _rebuild_grid_and_list(self):
        self.launch_grid()
        nl = self.nlist
        wp.launch(nl._build_kernel, self.n,
                  [self.grid.id, self.state.x, self.state.kind, self.prm, nl.radius, nl.max_n, nl.flag, nl.idx,
                   nl.count, nl.x_ref, nl.overflow], device=self.device)

    def grow_neighbour_list(self, max_n):
        """More Verlet-list slots per particle (after an overflow); the captured step graph holds the old list's
        address, so it is captured again."""
        self.nlist.grow(max_n)
        self.nb.idx = self.nlist.idx
        self._graph = None

    def invalidate_neighbours(self):
        """The particle arrays changed on the host side (reorder, restore, open boundaries, load): the next stage
        rebuilds the Verlet list."""
        if self.nlist is not None:
            self.nlist.invalidate()

    def launch_open_boundaries(self):
        st, sc = self.state, self.scratch
        wp.launch(obk.ob_stage, self.n, [self.grid.id, st.x, st.v, st.v_ext, st.rhop, st.kind, st.phase, st.mass, st.obid,
                                         self.prm, self.ob, sc.shift_scale], device=self.device)

    def launch_eos(self):
        launch_eos(self.passes.eos, self.n, self.particles, self.prm, self.device)

    def launch_walls(self):
        launch_walls(self.passes.walls, self.n, self.nb, self.particles, self.prm, self.scratch.p_wall_other,
                     self.device)

    def launch_gradients(self, update_shift=True):
        sc = self.scratch
        launch_gradients(self.passes.gradients, self.n, self.nb, self.particles, sc.p_wall_other, sc.shift_scale,
                         self.prm, update_shift, self.grads, self.device, self.block_dim)

    def launch_free_surface(self):
        launch_free_surface(self.passes.free_surface, self.n, self.nb, self.particles, self.grads, self.prm,
                            self.scratch.fs, self.device)

    def launch_shift(self):
        launch_shift(self.passes.mark_vicinity, self.passes.shift, self.n, self.nb, self.particles, self.grads,
                     self.scratch.shift_scale, self.prm, self.scratch.fs, self.device)

    def launch_rhs(self, reduce_stats=False):
        sc = self.scratch
        launch_rhs(self.passes.rhs, self.n, self.nb, self.particles, sc.p_wall_other, self.grads, sc.fs, self.prm,
                   self._n_stats(reduce_stats), sc.drho_dt, sc.dv_dt, sc.stats, self.device, self.block_dim)

    def _n_stats(self, reduce_stats):
        """How many leading particles the RHS reduces into the dt maxima (0: none)."""
        if not reduce_stats:
            return 0
        return self.n if self.stats_count is None else int(self.stats_count)

    def evaluate(self, reduce_stats: bool, update_shift: bool = True):
        """One right-hand-side evaluation at the current state."""
        self.launch_neighbours()
        if self.open:
            self.launch_open_boundaries()
        self.launch_eos()
        if self.has_walls:
            self.launch_walls()
        self.launch_gradients(update_shift)
        if self.cfg.pst and self.cfg.free_surface and update_shift:
            self.launch_free_surface()
            self.launch_shift()
        self.launch_rhs(reduce_stats)

    # ------------------------------------------------------------------ one time step
    def set_target(self, t_target: float):
        """The time steps never pass (the next output time); a device array, so a captured step graph sees it."""
        self.scratch.t_target.assign(np.array([t_target], np.float64))

    def step(self, t_target: float | None = None):
        """Advance one step, the step size chosen on the device and clamped so that time never passes the target
        (set_target, or t_target here).  Launches only: no host synchronisation, no allocation (graph-capturable)."""
        if t_target is not None:
            self.set_target(t_target)
        st, sc, prm, n, dev = self.state, self.scratch, self.prm, self.n, self.device
        every = self.model.shifting_every_stage
        rk_arrays = [st.x, st.v, st.rhop, sc.x0, sc.v0, sc.rhop0, sc.acc_x, sc.acc_v, sc.acc_r]
        for s, (w, c) in enumerate(self.stages):
            self.evaluate(reduce_stats=(s == 0), update_shift=(every or s == 0))
            if s == 0:
                self._compute_dt()
            wp.launch(
                integrate.rk_stage,
                n,
                [st.kind, sc.du, sc.drho_dt, sc.dv_dt, sc.dt, int(s == 0), w, c, prm] + rk_arrays,
                device=dev,
            )
            if self.halo is not None:
                self.halo.after_stage(self)  # ghosts take their owners' stage state before the next evaluate
        single = len(self.stages) == 0
        self.evaluate(reduce_stats=single, update_shift=(every or single))
        if single:
            self._compute_dt()
        wp.launch(
            integrate.rk_final,
            n,
            [st.kind, st.phase, sc.du, sc.drho_dt, sc.dv_dt, sc.dt, int(single), self.w_final, prm]
            + rk_arrays
            + [st.id, sc.err_count, sc.err_index, sc.err_rho],
            device=dev,
        )
        wp.launch(integrate.advance_time, 1, [sc.dt, sc.time, sc.step], device=dev)

    def run_steps(self, k: int):
        """k steps toward the target; on CUDA with use_graph, one captured CUDA graph per step (captured on first
        use; the arrays it reads keep their addresses, the reorder copies in place)."""
        # the arrays may have changed on the host since the last step (reorder, restore, open boundaries, load):
        # the first stage rebuilds the list (one rebuild per host check at most; they are due every few steps anyway)
        self.invalidate_neighbours()
        if self.use_graph and self.device.is_cuda and self.halo is None:  # no graph: host exchange inside the step
            if self._graph is not None and self._graph_n != self.n:
                self._graph = None  # the particle count changed: launch dimensions and array views differ
            if self._graph is None:
                self._graph_n = self.n
                with wp.ScopedCapture(device=self.device, force_module_load=True) as cap:
                    self.step()
                self._graph = cap.graph
            for _ in range(k):
                wp.capture_launch(self._graph)
        else:
            for _ in range(k):
                self.step()
                if self.halo is not None:
                    self.halo.after_step(self)  # migration between ranks, new ghost layer
                    self.invalidate_neighbours()

    def _compute_dt(self):
        sc = self.scratch
        if self.halo is not None:
            self.halo.reduce_stats(sc.stats)  # global maxima over all ranks (MPI allreduce)
        wp.launch(
            integrate.compute_dt,
            1,
            [sc.stats, self.prm, self.dt_fixed, self.dt_max, sc.t_target, sc.time, sc.dt, sc.dt_limits],
            device=self.device,
        )

    # ------------------------------------------------------------------ memory order (docs/performance.md)
    def reorder(self):
        """Permute every per-particle array into the hash grid's cell order (the physics does not change: sums
        only change order).  Between steps only: it uses the RK scratch arrays, dead there, as buffers."""
        st, sc, n, dev = self.state, self.scratch, self.n, self.device
        self.launch_grid()
        perm0, flags, pos = sc.fs, sc.nneigh, sc.perm_tmp  # fs, nneigh: derived, recomputed every stage
        wp.launch(reorder.grid_order, n, [self.grid.id, perm0], device=dev)
        wp.launch(reorder.fluid_flags, n, [perm0, st.kind, flags], device=dev)
        wp.utils.array_scan(st.active(flags), st.active(pos), inclusive=False)
        wp.launch(reorder.fluid_first, n, [perm0, flags, pos, n, sc.perm], device=dev)
        self._gather_all(n)

    def _gather_all(self, n):
        """a[k] <- a[perm[k]] for k < n, for every array that carries state across steps."""
        st, sc, dev = self.state, self.scratch, self.device
        tmp = {"vec3": (reorder.gather_vec3, sc.acc_x), "float": (reorder.gather_float, sc.acc_r),
               "int": (reorder.gather_int, sc.nneigh)}
        for dtype, arrays in st.permuted().items():
            kern, buf = tmp[dtype]
            for a in arrays:
                wp.launch(kern, n, [a, sc.perm, buf], device=dev)
                wp.copy(a, buf, count=n)

    # ------------------------------------------------------------------ open boundaries (docs/open-boundaries.md)
    def open_boundary_update(self):
        """Between steps: inlet -> fluid (spawning new inlet particles), fluid -> outlet, outlet -> deleted, then
        the compaction.  One host read of the counters.  Returns the counts and masses of this update."""
        st, sc, dev = self.state, self.scratch, self.device
        n = self.n
        sc.ob_counts.zero_()
        sc.ob_masses.zero_()
        wp.launch(obk.ob_convert, n, [n, self.capacity, self.next_id, st.x, st.v, st.rhop, st.mass, st.kind,
                                      st.phase, st.id, st.obid, st.wall_mirror, self.ob, self.prm,
                                      sc.ob_counts, sc.ob_masses], device=dev)
        counts = sc.ob_counts.numpy().astype(np.int64)
        by_phase = sc.ob_masses.numpy().astype(np.float64).reshape(obk.N_MASS, obk.MAX_PH)
        by_phase = by_phase[:, : self.pset.model.n_phases]
        masses = by_phase.sum(axis=1)
        spawned = int(counts[0])
        if n + spawned > self.capacity:
            raise CapacityError(
                f"particle capacity exceeded: the inlets need {n + spawned} slots, the device arrays hold "
                f"{self.capacity} (set a larger capacity: Simulation(capacity=...), warp-sph run --capacity N)")
        self.next_id += spawned
        n_new = n + spawned
        deleted = int(counts[4])
        st.n = n_new
        if deleted:
            flags, pos = sc.nneigh, sc.perm_tmp
            wp.launch(obk.alive_flags, n_new, [st.kind, flags], device=dev)
            wp.utils.array_scan(st.active(flags), st.active(pos), inclusive=False)
            wp.launch(obk.compact_order, n_new, [flags, pos, sc.perm], device=dev)
            n_alive = n_new - deleted
            self._gather_all(n_alive)
            st.n = n_alive
        names = ("spawned", "inlet_to_fluid", "fluid_to_outlet", "outlet_to_fluid", "deleted", "n_fluid",
                 "left_domain")
        out = {k: int(c) for k, c in zip(names, counts, strict=True)}
        out.update(mass_in=float(masses[0]), mass_out=float(masses[1]), mass_back=float(masses[2]),
                   mass_deleted=float(masses[3]), n=self.n)
        for k, name in enumerate(("mass_in", "mass_out", "mass_back", "mass_deleted")):
            out[name + "_by_phase"] = by_phase[k].tolist()
        return out

    def refresh(self):
        """Recompute derived fields (p, wall extrapolation, lambda, ||D||, free-surface class) for the current state,
        for output.  Does not change the trajectory: every stage recomputes them."""
        self.invalidate_neighbours()
        self.evaluate(reduce_stats=False, update_shift=True)  # (skip_grid: the invalidation rebuilds the grid too)
        if not (self.cfg.pst and self.cfg.free_surface):
            self.launch_free_surface()  # diagnostic only: the class is not used by a model without the PST
