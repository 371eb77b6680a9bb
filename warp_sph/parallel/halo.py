"""The Solver's MPI hook (Solver.halo): which particles a rank holds, and the three exchanges of a step.

Local particle order on every rank:  [owned fluid | ghost fluid | walls in the widened slab].
  after_stage   owners send x, v, rho - rho0 of the ghosts' particles; the ghost slots are overwritten (the ghosts were
                integrated like owned particles, with incomplete neighbourhoods at the layer's outer edge)
  reduce_stats  the dt maxima (|u|, |a|, nu, nu^delta of the owned particles) -> MPI allreduce max
  after_step    migration: every owned particle goes to the rank whose slab holds it (re-balanced every
                rebalance_every steps), then a new ghost layer is sent, and the local arrays are reloaded
The exchanges run on the host (numpy copies of the device arrays, pickled by mpi4py's alltoall): on a GPU these are
the device<->host copies of the owned stage state (28 B per particle per stage) and of the ghost layer."""
from __future__ import annotations

import numpy as np
import warp as wp

from warp_sph.kernels.enums import Kind

from ..errors import CapacityError, SimulationBlowUp
from . import comm as mpi
from .decomposition import (
    AXES,
    balanced_slabs,
    decomposition_axis,
    halo_width,
    histogram_edges,
    local_histogram,
    step_displacement_bound,
)

# a particle's record on the host: the fields that travel with it between ranks
RECORD = {"x": wp.vec3, "v": wp.vec3, "rhop": float, "mass": float, "kind": wp.int32, "phase": wp.int32,
          "id": wp.int32, "wall_mirror": wp.vec3}


def take(rec: dict, idx) -> dict:
    return {k: a[idx] for k, a in rec.items()}


def concat(recs: list) -> dict:
    return {k: np.concatenate([r[k] for r in recs]) for k in RECORD}


def pset_records(pset, mask) -> dict:
    ids = pset.id if pset.id is not None else np.arange(pset.n, dtype=np.int32)
    wm = pset.wall_mirror if pset.wall_mirror is not None else np.zeros((pset.n, 3), np.float32)
    src = {"x": pset.x, "v": pset.v, "rhop": pset.rhop, "mass": pset.mass, "kind": pset.kind, "phase": pset.phase,
           "id": ids, "wall_mirror": wm}
    return {k: np.ascontiguousarray(np.asarray(src[k])[mask], dtype=np.float32 if RECORD[k] != wp.int32 else np.int32)
            for k in RECORD}


class Halo:
    """Decomposition state of one rank.  Built from the global ParticleSet (every rank builds the scene);
    `local` is the first local particle set, loaded into the Solver by the driver (then attach)."""

    def __init__(self, comm, pset, cfg, rebalance_every=20, width=None):
        self.comm, self.rank, self.size = comm, comm.rank, comm.size
        self.dim, self.dx = pset.dim, pset.dx
        self.R = 2.0 * pset.h
        self.axis = decomposition_axis(pset)
        fluid = pset.kind == Kind.FLUID
        self.walls = pset_records(pset, ~fluid)  # static: every rank keeps those in its widened slab
        # width: an override for experiments only (a layer narrower than halo_width gives wrong results)
        self.width = float(width) if width is not None else halo_width(cfg, pset, has_walls=bool(np.any(~fluid)))
        self.max_step_move = step_displacement_bound(pset)  # the motion in one step that the halo width allows
        self.rebalance_every = int(rebalance_every)
        self.edges = histogram_edges(pset, self.axis)
        self.steps = 0
        self.max_displacement = 0.0  # largest measured move along the axis in one step (diagnostic)
        fl = pset_records(pset, fluid)
        self.n_total_fluid = len(fl["id"])
        self.mass_total = float(np.sum(fl["mass"], dtype=np.float64))
        self.slabs = self._balance(fl["x"][:, self.axis], summed=True)  # every rank holds all the fluid here
        mine = self.slabs.owner(fl["x"][:, self.axis]) == self.rank
        self.local = self._layout(self._sorted(take(fl, mine)))
        self.solver = None

    # ------------------------------------------------------------------ decomposition
    def _balance(self, x_axis, summed=False):
        """Slabs at the count quantiles of the fluid; x_axis: this rank's particles (summed: those of all ranks)."""
        hist = local_histogram(x_axis, self.edges)
        if not summed:
            glob = np.empty_like(hist)
            self.comm.Allreduce(hist, glob, op=mpi.op("sum"))
            hist = glob
        return balanced_slabs(hist, self.edges, self.size, self.axis, self.R, self.dx)

    @staticmethod
    def _sorted(rec):
        return take(rec, np.argsort(rec["id"], kind="stable"))

    def _layout(self, owned: dict) -> dict:
        """Owned particles (sorted by id) -> ghosts from the other ranks -> walls: the local particle set.  Sets the
        send lists that after_stage uses until the next step."""
        a, W = self.axis, self.width
        xa = owned["x"][:, a]
        self.send_idx = [np.nonzero(self.slabs.in_extended(xa, r, W))[0] if r != self.rank else np.zeros(0, int)
                         for r in range(self.size)]
        recv = self.comm.alltoall([take(owned, idx) for idx in self.send_idx])
        ghosts = concat(recv)
        wall_mask = self.slabs.in_extended(self.walls["x"][:, a], self.rank, W)
        walls = take(self.walls, wall_mask)
        self.owned = owned
        self.n_own, self.n_ghost, self.n_wall_local = len(owned["id"]), len(ghosts["id"]), len(walls["id"])
        # walls written to the output by this rank: those inside its own slab (each wall exactly once)
        self.output_ids = np.concatenate(
            [owned["id"], walls["id"][self.slabs.owner(walls["x"][:, a]) == self.rank]])
        return concat([owned, ghosts, walls])

    # ------------------------------------------------------------------ Solver hooks
    def attach(self, solver):
        """Called once the Solver holds `local`."""
        self.solver = solver
        solver.halo = self
        solver.stats_count = self.n_own

    def after_stage(self, solver):
        st, n = solver.state, self.n_own
        pack = np.concatenate([_host(st.x, n), _host(st.v, n), _host(st.rhop, n)[:, None]], axis=1)
        recv = self.comm.alltoall([pack[idx] for idx in self.send_idx])
        g = np.concatenate(recv) if recv else np.zeros((0, 7), np.float32)
        if len(g):
            off, dev = self.n_own, solver.device
            _put(st.x, g[:, 0:3], wp.vec3, off, dev)
            _put(st.v, g[:, 3:6], wp.vec3, off, dev)
            _put(st.rhop, g[:, 6], float, off, dev)

    def reduce_stats(self, stats):
        s = stats.numpy().astype(np.float32)
        out = np.empty_like(s)
        self.comm.Allreduce(s, out, op=mpi.op("max"))
        stats.assign(out)

    def after_step(self, solver):
        st, n, a = solver.state, self.n_own, self.axis
        errs = solver.scratch.err_count.numpy().astype(np.int64)  # the blow-up detector's counters of this step
        if self.comm.allreduce(int(errs.sum()), op=mpi.op("sum")) > 0:
            return  # no migration of NaN or runaway particles: the run's next check reports the blow-up
        owned = dict(self.owned)
        owned["x"], owned["v"], owned["rhop"] = _host(st.x, n), _host(st.v, n), _host(st.rhop, n)
        move = float(np.max(np.abs(owned["x"][:, a] - self.owned["x"][:, a]))) if n else 0.0
        move = self.comm.allreduce(move, op=mpi.op("max"))
        self.max_displacement = max(self.max_displacement, move)
        if move > self.max_step_move:
            raise SimulationBlowUp(
                f"a particle moved {move:.3g} m along {AXES[a]} in one step, more than the MPI halo allows "
                f"({self.max_step_move:.3g} m): the ghost layer was too thin for this step", {"halo": move}, None)
        self.steps += 1
        if self.rebalance_every > 0 and self.steps % self.rebalance_every == 0:
            self.slabs = self._balance(owned["x"][:, a])
        dest = self.slabs.owner(owned["x"][:, a])
        recv = self.comm.alltoall([take(owned, dest == r) for r in range(self.size)])
        self.load(solver, self._layout(self._sorted(concat(recv))))

    def load(self, solver, local):
        st = solver.state
        n = len(local["id"])
        if n > st.capacity:
            raise CapacityError(
                f"rank {self.rank}: {n} particles (owned {self.n_own} + ghosts {self.n_ghost} + walls "
                f"{self.n_wall_local}) exceed the {st.capacity} device slots (set a larger capacity: --capacity N)",
                {"capacity": st.capacity}, None)
        for k, dt in RECORD.items():
            _put(getattr(st, k), local[k], dt, 0, solver.device)
        _put(st.v_ext, local["v"], wp.vec3, 0, solver.device)
        st.n = n
        solver.stats_count = self.n_own

    # ------------------------------------------------------------------ diagnostics
    def counts(self) -> dict:
        return {"owned": self.n_own, "ghost": self.n_ghost, "wall": self.n_wall_local}

    def conservation(self) -> tuple:
        """(fluid particles, fluid mass) summed over the ranks (float64)."""
        n = self.comm.allreduce(self.n_own, op=mpi.op("sum"))
        m = self.comm.allreduce(float(np.sum(self.owned["mass"], dtype=np.float64)), op=mpi.op("sum"))
        return n, m


def _host(arr, n):
    """The first n entries of a device array as numpy (a copy of n entries on a GPU)."""
    if n == 0:
        return arr.numpy()[:0].copy()
    return np.array(arr[:n].numpy())  # a copy: on the CPU, numpy() is a view of the device memory


def _put(dst, src, dtype, offset, device):
    src = np.ascontiguousarray(src)
    if len(src):
        wp.copy(dst, wp.array(src, dtype=dtype, device=device), dest_offset=offset, count=len(src))
