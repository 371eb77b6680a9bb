"""DistributedSimulation: the Simulation run loop on one rank of an MPI job (issue 9).

Every rank builds the scene, keeps the particles of its slab plus a ghost layer (halo.Halo) and advances them with
its own Solver; the steps are identical on all ranks (global dt).  Output is gathered: rank 0 writes one combined
snapshot per output time with the serial writer (io/hdf5.py), the XDMF index, the summary and, from the combined
data, the USD stage (the CLI's callback).  Open boundaries and restarts are not supported under MPI yet."""
from __future__ import annotations

import dataclasses
import json
import os
import shutil

import numpy as np

from ..errors import ConfigError, SimulationBlowUp
from ..io.atomic import atomic_output
from ..io.hdf5 import write_snapshot
from ..performance import Performance
from ..scene import Scene
from ..simulation import Simulation, init_warp
from ..solver import pass_config
from . import comm as mpi
from .halo import Halo

# snapshot entries that are not per-particle arrays
_META_ARRAYS = ("domain_lo", "domain_hi", "period", "gravity")


def rank_device(device: str, comm) -> str:
    """'cuda' -> cuda:<node-local rank mod GPU count>: one GPU per rank."""
    if device != "cuda":
        return device
    import warp as wp

    init_warp()
    if not wp.is_cuda_available():
        return device  # resolve_device reports it
    return f"cuda:{mpi.local_rank(comm) % wp.get_cuda_device_count()}"


class DistributedSimulation(Simulation):
    """Simulation(scene, device, out_dir, ...) on the ranks of `comm` (default MPI.COMM_WORLD).

    rebalance_every: steps between load balances (slab boundaries moved to the particle-count quantiles; 0 never).
    halo_width: override of the ghost-layer width [m] for experiments (decomposition.halo_width is the safe one)."""

    def __init__(self, scene, device="cpu", out_dir=None, quiet=False, restart=None, check_every=20,
                 progress_interval=2.0, performance=None, capacity=None, comm=None, rebalance_every=20,
                 halo_width=None):
        self.comm = comm if comm is not None else mpi.world()
        self.is_root = self.comm.rank == 0
        if restart is not None:
            raise ConfigError("--restart is not supported under MPI yet (run the restart on one process)")
        if not isinstance(scene, Scene):
            raise ConfigError(f"DistributedSimulation needs a warp_sph.Scene, got {type(scene).__name__}")
        pset = scene.build()
        if pset.open_boundaries:
            raise ConfigError(f"scene {pset.name!r} has open boundaries (inlets/outlets), which the MPI decomposition "
                              "does not support yet: run it on one process")
        perf = performance if performance is not None else Performance()
        if not isinstance(perf, Performance):
            raise ConfigError(f"performance must be a warp_sph.Performance, got {type(perf).__name__}")
        # the particle order is the halo's (owned | ghosts | walls) and the step exchanges data on the host
        perf = Performance(reorder_every=0, cuda_graph=False, surface_scatter=perf.surface_scatter,
                           grid_cell_factor=perf.grid_cell_factor, block_dim=perf.block_dim)
        cfg = dataclasses.replace(pass_config(pset), surface_scatter=perf.surface_scatter)
        if isinstance(rebalance_every, bool) or not isinstance(rebalance_every, (int, np.integer)) \
                or rebalance_every < 0:
            raise ConfigError(f"rebalance_every must be an integer >= 0 (0 = never), got {rebalance_every!r}")
        self.halo = Halo(self.comm, pset, cfg, rebalance_every=rebalance_every, width=halo_width)
        local = self.halo.local
        n_local = len(local["id"])
        if capacity is None:  # headroom for migration and a thicker ghost layer; at most every particle
            capacity = min(pset.n, 2 * n_local + 4096)
        capacity = max(int(capacity), n_local)
        local_pset = dataclasses.replace(pset, capacity=None, id=local["id"], obid=None,
                                         **{k: local[k] for k in ("x", "v", "rhop", "mass", "kind", "phase",
                                                                  "wall_mirror")})
        super().__init__(local_pset, device=rank_device(device, self.comm), out_dir=out_dir if self.is_root else None,
                         quiet=quiet or not self.is_root, check_every=check_every,
                         progress_interval=progress_interval, performance=perf, capacity=capacity)
        self.halo.attach(self.solver)
        self.scene, self.pset, self._n_fluid = scene, pset, pset.n_fluid  # the global ones (metrics, summary)
        self.local_pset = local_pset

    # ------------------------------------------------------------------ checks (collective)
    def _sync_and_check(self):
        sc = self.solver.scratch
        self._time = float(sc.time.numpy()[0])
        self._step = int(sc.step.numpy()[0])
        self._dt = float(sc.dt.numpy()[0])
        if self._dt > 0:
            self._dt_last_nonzero = self._dt
        errs = sc.err_count.numpy().astype(np.int64)
        total = np.empty_like(errs)
        self.comm.Allreduce(errs, total, op=mpi.op("sum"))
        if np.any(total > 0):
            self._blow_up_all(errs, total)

    def _blow_up_all(self, errs, total):
        from warp_sph.kernels.integrate import ERR_NAMES

        st = self.solver.state
        idx = self.solver.scratch.err_index.numpy()
        x, pid = st.x.numpy(), st.id.numpy()
        lines = []
        for code, name in enumerate(ERR_NAMES):
            if errs[code] > 0:
                hit = np.nonzero(pid == int(idx[code]))[0]  # idx holds particle ids
                where = f" at x={np.round(x[int(hit[0]), :self.pset.dim], 5).tolist()}" if len(hit) else ""
                lines.append(f"  rank {self.comm.rank}: {name}: {errs[code]} flag(s) (particle-steps since the last check); first #{int(idx[code])}"
                             + where)
        lines = sum(self.comm.allgather(lines), [])
        kept = self._keep_last_output()
        msg = (f"simulation blew up between t={self._backup_time:.6g} s (step {self._backup_step}) and t="
               f"{self._time:.6g} s (step {self._step}) on {self.comm.size} MPI ranks:\n" + "\n".join(lines)
               + (f"\nlast good state written to {kept} (the last output snapshot: under MPI the state at the last "
                  f"check is not kept)" if kept else "\n(no snapshot was written before the blow-up)"))
        self.status, self.status_message = "blew_up", msg
        diag = {name: int(total[c]) for c, name in enumerate(ERR_NAMES) if total[c] > 0}
        raise SimulationBlowUp(msg, diag, None)

    def _keep_last_output(self):
        """Rank 0 copies the last written snapshot (complete: written atomically) to out_dir/last_good.h5."""
        path = None
        if self.is_root and self.out_dir is not None and self.snapshot_files:
            path = os.path.join(self.out_dir, "last_good.h5")
            with atomic_output(path) as tmp:
                shutil.copyfile(self.snapshot_files[-1], tmp)
            self.last_good_path = path
        return self.comm.bcast(path, root=0)

    def _stalled(self, target):
        out_dir, self.out_dir = self.out_dir, None  # the last good snapshot would be a collective write: none here
        try:
            super()._stalled(target)
        finally:
            self.out_dir = out_dir

    def _save_backup(self):  # only the time of the last check (the blow-up message); the layout changes every step
        self._backup_time, self._backup_step = self._time, self._step

    # ------------------------------------------------------------------ output (collective; rank 0 writes)
    def snapshot(self) -> dict | None:
        """The combined snapshot of all ranks, in id order, on rank 0 (None on the others).  Collective."""
        local = super().snapshot()
        n = len(local["id"])
        keep = np.isin(local["id"], self.halo.output_ids)
        per_particle = {k: v[keep] for k, v in local.items()
                        if isinstance(v, np.ndarray) and v.ndim >= 1 and len(v) == n and k not in _META_ARRAYS}
        parts = self.comm.gather(per_particle, root=0)
        if not self.is_root:
            return None
        snap = {k: v for k, v in local.items() if k not in per_particle}
        ids = np.concatenate([p["id"] for p in parts])
        order = np.argsort(ids, kind="stable")
        for k in per_particle:
            snap[k] = np.concatenate([p[k] for p in parts])[order]
        snap["n_fluid"], snap["n_wall"] = self.pset.n_fluid, self.pset.n_wall
        snap["mpi_ranks"] = self.comm.size
        return snap

    def save(self, path):
        snap = self.snapshot()
        if snap is not None:
            snap["output_index"] = self._snapshot_base + len(self.snapshot_files) - 1
            write_snapshot(path, snap, json.dumps(self.model.to_dict()))

    def _output(self, callback):
        need = self.out_dir is not None or (self.scene is not None and self.scene.metrics is not None) \
            or callback is not None
        need = self.comm.bcast(need, root=0)
        if not need:
            return
        snap = self.snapshot()
        if self.is_root:
            self._record_output(snap, callback)

    # ------------------------------------------------------------------ summary
    def summary(self) -> dict:
        out = super().summary()
        counts = self.comm.gather(self.halo.counts(), root=0)
        n_fluid, mass = self.halo.conservation()
        out["particles"] = {"total": self.pset.n, "fluid": self.pset.n_fluid, "wall": self.pset.n_wall}
        out["mpi"] = {"ranks": self.comm.size, "axis": "xyz"[self.halo.axis], "halo_width": self.halo.width,
                      "slab_bounds": self.halo.slabs.bounds.tolist(), "rebalance_every": self.halo.rebalance_every,
                      "per_rank": counts, "fluid_particles": n_fluid, "fluid_mass": mass,
                      "max_step_displacement": self.halo.max_displacement}
        return out

    def write_summary(self, path=None, status=None, message=None):
        s = self.summary()  # collective
        return self._write_summary_json(s, path, status, message) if self.is_root else None
