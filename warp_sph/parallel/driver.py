"""DistributedSimulation: the Simulation run loop on one rank of an MPI job.

Every rank builds the scene, keeps the particles of its slab plus a ghost layer (halo.Halo) and advances them with
its own Solver; the steps are identical on all ranks (global dt).  Output is gathered: rank 0 writes one combined
snapshot per output time with the serial writer (io/hdf5.py), the XDMF index, the summary and, from the combined
data, the USD stage (a sink the CLI attaches).  The rank's Simulation is composed with the halo (the exchange, in
its Solver) and a collective guard (guard.py: the blow-up check of all ranks at once); the snapshot is gathered
over the fields of warp_sph/snapshot.py.  Open boundaries and restarts are not supported under MPI yet."""
from __future__ import annotations

import dataclasses
import json

import numpy as np

from ..device import init_warp
from ..errors import ConfigError
from ..io.hdf5 import write_snapshot
from ..performance import Performance
from ..scene import Scene
from ..simulation import Simulation
from ..sinks import MetricsSink
from ..snapshot import FIELDS, per_particle
from ..solver import pass_config
from ..summary import write_summary_json
from . import comm as mpi
from .guard import CollectiveGuard
from .halo import Halo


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
    halo_width: override of the ghost-layer width [m] for experiments (decomposition.halo_width is the safe one).
    option_names: as Simulation's (how the messages spell the options)."""

    def __init__(self, scene, device="cpu", out_dir=None, quiet=False, restart=None, check_every=20,
                 progress_interval=2.0, performance=None, capacity=None, comm=None, rebalance_every=20,
                 halo_width=None, option_names=None):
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
        # the rank's particles: the state a restart reads (snapshot.py, ParticleSet names) and the wall mirrors
        state = [f.pset for f in FIELDS if f.pset is not None and f.pset not in ("id", "obid")] + ["wall_mirror"]
        local_pset = dataclasses.replace(pset, capacity=None, id=local["id"], obid=None,
                                         **{k: local[k] for k in state})
        guard = CollectiveGuard(self.comm, lambda: self.snapshot_files[-1] if self.snapshot_files else None)
        super().__init__(local_pset, device=rank_device(device, self.comm), out_dir=out_dir if self.is_root else None,
                         quiet=quiet or not self.is_root, check_every=check_every,
                         progress_interval=progress_interval, performance=perf, capacity=capacity, guard=guard,
                         option_names=option_names)
        self.writes_snapshots = out_dir is not None  # by rank 0, for all: the output limits are checked on every rank
        self.halo.attach(self.solver)
        self.scene, self.pset, self._n_fluid = scene, pset, pset.n_fluid  # the global ones (metrics, summary)
        self.local_pset = local_pset
        if self.is_root and scene.metrics is not None:  # rank 0 measures the gathered snapshot
            self.attach(MetricsSink(scene, self.metrics_history))

    # ------------------------------------------------------------------ output (collective; rank 0 writes)
    def snapshot(self, order: str = "id") -> dict | None:
        """The combined snapshot of all ranks, in id order (whatever `order`), on rank 0 (None on the others).
        Collective: every rank's owned particles of the FIELDS entries (warp_sph/snapshot.py), concatenated."""
        local = super().snapshot()
        keep = np.isin(local["id"], self.halo.output_ids)
        fields = {k: local[k][keep] for k in per_particle(local)}
        parts = self.comm.gather(fields, root=0)
        if not self.is_root:
            return None
        snap = {k: v for k, v in local.items() if k not in fields}
        ids = np.concatenate([p["id"] for p in parts])
        order = np.argsort(ids, kind="stable")
        for k in fields:
            snap[k] = np.concatenate([p[k] for p in parts])[order]
        snap["n_fluid"], snap["n_wall"] = self.pset.n_fluid, self.pset.n_wall
        snap["mpi_ranks"] = self.comm.size
        return snap

    def save(self, path):
        snap = self.snapshot()
        if snap is not None:
            snap["output_index"] = self._snapshot_base + len(self.snapshot_files) - 1
            write_snapshot(path, snap, json.dumps(self.model.to_dict()))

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

    summary_at_outputs = False  # summary() is collective: written at the end of a run on every rank, not per output

    def write_summary(self, path=None, status=None, message=None):
        s = self.summary()  # collective
        return write_summary_json(s, path, self.out_dir, status, message) if self.is_root else None
