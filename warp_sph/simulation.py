"""Simulation: the time loop around the Solver — output times, host checks, progress — and nothing else.

What a run needs beside the loop lives in its own module, and Simulation only composes them:
    device.py     the Warp device              restart.py   what a restart or resume continues from
    resolve.py    c0, dt limits of the model   run_guard.py backup, blow-up check and replay, last_good.h5
    snapshot.py   the snapshot's field table   sinks.py     where snapshots go (HDF5 + XDMF, metrics, callback)
    summary.py    summary.json                 run_rules.py the rules of a run (folder options, resume, limits)
    state_snapshot.py  the snapshot of the Solver's state, from the field table
The CLI attaches further sinks (the USD writer) with attach(); the MPI driver (parallel/driver.py) passes a
collective guard."""
from __future__ import annotations

import json
import math
import os
import sys
import time as _time
import warnings

import numpy as np
import warp as wp

from warp_sph.kernels.integrate import TARGET_TOL

from . import run_rules
from .device import resolve_device
from .errors import CapacityError, ConfigError, SimulationBlowUp
from .io.atomic import ensure_dir, remove_stale_temporaries
from .io.hdf5 import write_snapshot
from .io.run_dir import CHECKPOINT, RunLock, check_out_dir, check_restart_folder, latest_restart_point
from .model import Model
from .particle_set import ParticleSet
from .performance import Performance
from .resolve import check_fixed_dt, check_initial_mach, resolve
from .restart import load_restart, previous_summary
from .run_guard import RunGuard
from .scene import Scene
from .sinks import CallbackSink, Hdf5Sink, MetricsSink, SummarySink
from .solver import Solver
from .state_snapshot import state_snapshot
from .summary import run_summary, write_summary_json


def wall_clock() -> float:
    """Wall-clock seconds (monotonic): the run's timings and its wall limit (tests replace it by a fake clock)."""
    return _time.perf_counter()


def _positive_int(name, value):
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
        raise ConfigError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def _no_memory_message(device, pset, capacity, why):
    return (f"device {device.alias}: not enough memory for {pset.n:,} particles"
            + (f" (capacity {capacity:,})" if capacity else "")
            + f" ({why}); use a smaller resolution" + (" or capacity" if capacity else ""))


class Simulation:
    """Runs a scene on a device.

    sim = Simulation(scene, device="cpu", out_dir=None, quiet=False)
    sim.run(t_end=1.0, output_every=0.1)    # snapshots at each output time (HDF5 files when out_dir is set)
    snap = sim.snapshot()                   # dict of numpy arrays plus "time" and "step" (warp_sph/snapshot.py)
    sim.attach(sink)                        # a further sink: sink.write(snapshot) at each output, sink.close()
    """

    summary_at_outputs = True  # summary.json rewritten at each output (SummarySink); the MPI driver's is collective

    def __init__(self, scene, device="cpu", out_dir=None, quiet=False, restart=None, check_every=20,
                 progress_interval=2.0, performance=None, capacity=None, restart_model=None, overwrite=False,
                 resume=False, guard=None, option_names=None):
        """restart: a snapshot file to continue from.  The run then continues with the particles, time, step *and
        Model* stored in the snapshot (the scene only supplies what a snapshot does not hold: metrics, open-boundary
        geometry); restart_model, a dict of Model fields, changes that stored model (e.g. {"lambda_candidate": 0.9})
        and is an error without restart.

        out_dir: the run's folder.  It must not hold another run (run_dir.check_out_dir) unless overwrite=True
        (which deletes that run's files) or resume=True; a restart writes into its snapshot's own folder, where
        nothing was written after the snapshot (run_dir.check_restart_folder; overwrite=True deletes what was), or
        into a folder that holds no run; one process at a time writes to it (the lock
        out_dir/.warp-sph.lock, see run_dir.RunLock; close() gives it back, a dead process's lock is taken over).
        resume=True continues the run in out_dir from its latest snapshot or checkpoint (a new run where it holds
        none): the scene must be built as that run's was (name, resolution, parameters, model; a difference is a
        ConfigError naming it), and summary.json goes on covering the whole run.

        guard: a function (solver, device, check_every, model, dim, on_restore, save_last_good) -> run guard
        (default RunGuard; the MPI driver passes its collective one).

        option_names: how the messages of the run's rules spell its options (run_rules.OptionNames; default the
        keywords of this API, the CLI passes its options).  The rules, the CLI's too: warp_sph/run_rules.py."""
        self.option_names = option_names if option_names is not None else run_rules.API
        self.device = resolve_device(device)
        if isinstance(scene, Scene):
            self.scene = scene
            pset = scene.build()
        elif isinstance(scene, ParticleSet):
            self.scene, pset = None, scene
        else:
            raise ConfigError(f"Simulation needs a warp_sph.Scene, got {type(scene).__name__}")
        self.out_dir = out_dir
        self._lock = None
        if out_dir is not None:
            ensure_dir(out_dir, "out_dir")
            self._lock = RunLock(out_dir).acquire()
            remove_stale_temporaries(out_dir)  # of writes killed half-way (the lock's holder is the only writer)
        try:
            self._setup(pset, out_dir, quiet, restart, check_every, progress_interval, performance, capacity,
                        restart_model, overwrite, resume, guard or RunGuard)
        except BaseException:
            self.close()
            raise

    def close(self):
        """Close the sinks and give back the lock of out_dir (a later Simulation of another process may then write
        there)."""
        for sink in getattr(self, "_sinks", []):
            sink.close()
        self._sinks = []
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def attach(self, sink):
        """Add a sink (write(snapshot) at each output time, close() at close()) after the built-in ones."""
        self._sinks.append(sink)
        return sink

    def _setup(self, pset, out_dir, quiet, restart, check_every, progress_interval, performance, capacity,
               restart_model, overwrite, resume, make_guard):
        names = self.option_names
        run_rules.check_folder_options(out_dir, resume, restart, overwrite, names)
        if resume:
            if restart_model:
                raise ConfigError("restart_model changes a restarted run's model; a resumed run keeps its own")
            restart = latest_restart_point(out_dir)  # None: nothing to resume, a new run
        elif out_dir is not None and restart is None:
            check_out_dir(out_dir, overwrite=overwrite, names=names.folder)
        elif out_dir is not None:  # a restart: into its snapshot's own folder, or one that holds no run
            check_restart_folder(out_dir, restart, overwrite=overwrite, names=names.folder)
        self.resumed_from = restart if resume else None
        self.writes_snapshots = out_dir is not None
        scene_arguments = dict(self.scene.load_arguments) if self.scene is not None and \
            self.scene.load_arguments else None
        point = load_restart(restart, pset, self.scene, scene_arguments, resume, restart_model, out_dir, names)
        pset, t0, step0 = point.pset, point.t0, point.step0
        self._snapshot_base, self._recorded = point.snapshot_base, point.recorded
        self._scene_arguments = point.scene_arguments
        self.restarted_from = restart
        # the summary of the run this one continues (same folder): its pieces, metrics and snapshots
        self.previous_summary = previous_summary(out_dir, restart, t0, self._snapshot_base)
        check_fixed_dt(pset.model, pset.h)  # a fixed dt above the acoustic CFL limit: refused before any step
        self.pset = pset
        self.resolved = resolve(pset.model, pset)
        check_initial_mach(pset, self.resolved.phases)  # a start far above the weakly-compressible range: refused
        self.quiet = quiet
        self.check_every = _positive_int("check_every", check_every)
        self.progress_interval = progress_interval
        if performance is None:
            performance = Performance()
        if not isinstance(performance, Performance):
            raise ConfigError(f"performance must be a warp_sph.Performance, got {type(performance).__name__}")
        self.performance = performance.resolved(self.device, self.check_every)
        self._last_reorder = None
        self.solver = self._make_solver(pset, capacity)
        sc = self.solver.scratch
        sc.time.assign(np.array([t0], np.float64))
        sc.step.assign(np.array([step0], np.int32))
        self._time, self._step = t0, step0
        # the last step's dt as the run that wrote the restart file saw it: the host checks then fall on the same
        # steps as in an uninterrupted run (open boundaries convert and delete particles at the checks)
        self._dt = float(self._recorded.get("dt_last", 0.0))
        self._dt_last_nonzero = float(self._recorded.get("dt_last_nonzero", 0.0))
        if "next_id" in self._recorded:
            self.solver.next_id = max(self.solver.next_id, int(self._recorded["next_id"]))
        self.start = (t0, step0)
        self._every, self._t_end = self._recorded.get("output_every"), self._recorded.get("t_end")
        self.wall_limit = None
        self.checkpoint_path = None
        self.wall_seconds = 0.0
        self.steps_run = 0
        self.status = "ok"  # "ok", "blew_up", "interrupted" or "failed" (recorded in summary.json)
        self.status_message = None
        self._n_fluid = pset.n_fluid
        # open boundaries: mass through them since the start (float64 sums of the per-check device sums)
        self.ob_totals = point.ob_totals
        self.ob_last = None
        self.guard = make_guard(self.solver, self.device, self.check_every, pset.model, pset.dim,
                                on_restore=self._restored, save_last_good=self._save_last_good)
        self.notes = []  # what the run changed on its own and said so (a Verlet list grown after an overflow)
        self._backup()
        self.last_snapshot = None  # the snapshot dict of the latest output (for output callbacks)
        self.metrics_history, self.snapshot_files = [], []
        self._hdf5 = None
        self._sinks, self._run_sinks = [], []
        if out_dir is not None:
            self._hdf5 = self.attach(Hdf5Sink(out_dir, self._snapshot_base, self._run_attrs,
                                              lambda: json.dumps(self.model.to_dict()), self.snapshot_files))
        if self.scene is not None and self.scene.metrics is not None:
            self.attach(MetricsSink(self.scene, self.metrics_history))
        if out_dir is not None and self.summary_at_outputs:
            self.attach(SummarySink(self.write_summary))  # after the metrics: the summary includes this output

    def _make_solver(self, pset, capacity):
        perf = self.performance
        try:
            with wp.ScopedDevice(self.device):
                solver = Solver(pset, self.device, surface_scatter=perf.surface_scatter,
                                grid_cell_factor=perf.grid_cell_factor, block_dim=perf.block_dim, capacity=capacity,
                                neighbour_list=perf.neighbour_list, verlet_skin=perf.verlet_skin,
                                max_neighbours=perf.max_neighbours,
                                verlet_skip_grid=perf.verlet_skip_grid)
        except MemoryError:
            raise ConfigError(_no_memory_message(self.device, pset, capacity, "host memory")) from None
        except RuntimeError as e:
            if "Failed to allocate" not in str(e):
                raise
            raise ConfigError(_no_memory_message(self.device, pset, capacity, str(e))) from None
        solver.use_graph = perf.cuda_graph
        return solver

    # ------------------------------------------------------------------ properties
    @property
    def time(self) -> float:
        return self._time

    @property
    def step_count(self) -> int:
        return self._step

    @property
    def model(self) -> Model:
        return self.pset.model

    @property
    def dt(self) -> float:
        """The last step taken [s] (read at the last host check; 0 before the first step)."""
        return self._dt

    def dt_limits(self) -> dict:
        """The time-step limits of the last step [s], by name (kernels/integrate.py compute_dt; reads the device)."""
        return dict(zip(self._LIMIT_NAMES, self._dt_limits().tolist(), strict=True))

    @property
    def n_fluid(self):
        """Fluid particles now (open boundaries change it at the host checks)."""
        return self._n_fluid

    # ------------------------------------------------------------------ run loop
    def run(self, t_end: float, output_every: float | None = None, callback=None, wall_limit: float | None = None):
        """Advance to t_end [s]; output (snapshot, metrics, callback(sim)) every output_every seconds.

        wall_limit [s of wall-clock time from this call]: stop at the first host check (every check_every steps)
        past it, write the checkpoint out_dir/checkpoint.h5 (a restart file, not an output: the snapshot series
        stays that of an uninterrupted run) and return with status "wall_limit"; Simulation(scene,
        out_dir=..., resume=True).run(t_end, ...) continues it.  A resumed run whose t_end is reached returns at
        once (nothing written).  The rules it checks first (the end time, the output interval, the step and output
        counts): plan(), warp_sph/run_rules.py."""
        wall_limit = run_rules.check_wall_limit(wall_limit, self.option_names)
        p = self.plan(t_end, output_every)
        if p.finished:
            return self  # a finished run: nothing to do
        if p.warning and not self.quiet:
            warnings.warn(p.warning, stacklevel=2)
        t_end, every = p.t_end, p.every
        self._every, self._t_end, self.wall_limit = every, t_end, wall_limit
        # an output time counts as reached within 1e-6 dt (see _reached), so a run restarted from the snapshot of
        # output k must resume with output k+1 even if its time lies a little below k*every
        k_next = math.floor(self._time / every + 2e-6) + 1
        next_out = min(k_next * every, t_end)
        wall0 = wall_clock()
        deadline = None if wall_limit is None else wall0 + wall_limit
        steps0 = self._step
        self.status, self.status_message = "running", None
        try:
            self._run_sinks = [CallbackSink(self._callback(callback))] if callback is not None else []
            stopped = self._run_loop(t_end, every, k_next, next_out, wall0, steps0, deadline)
        except SimulationBlowUp as e:
            self.status, self.status_message = "blew_up", str(e)
            raise
        except KeyboardInterrupt:
            self.status, self.status_message = "interrupted", "interrupted by the user"
            raise
        except BaseException as e:
            self.status, self.status_message = "failed", f"{type(e).__name__}: {e}"
            raise
        finally:
            self._run_sinks = []
            self.wall_seconds += wall_clock() - wall0
            self.steps_run += self._step - steps0
        self.status = "ok"
        if stopped:
            self.status = "wall_limit"
            self.status_message = (f"stopped at the wall limit ({wall_limit:g} s) at t={self._time:.6g} s "
                                   f"(step {self._step}) of t_end={t_end:.6g} s")
            if self.out_dir is not None:
                self.checkpoint_path = self.save_checkpoint(os.path.join(self.out_dir, CHECKPOINT))
        elif self.out_dir is not None and os.path.isfile(os.path.join(self.out_dir, CHECKPOINT)):
            os.remove(os.path.join(self.out_dir, CHECKPOINT))  # the run reached t_end: its restart file is stale
        return self

    def plan(self, t_end, output_every=None) -> run_rules.RunPlan:
        """What run(t_end, output_every) will do (run_rules.RunPlan: the end time, the output interval, the step and
        output counts, whether a resumed run is finished), or the ConfigError run() would raise; nothing runs."""
        return run_rules.plan(t_end, output_every, self.run_start(), self.option_names)

    def run_start(self) -> run_rules.RunStart:
        """Where a run() would start: what run_rules.plan checks it against."""
        return run_rules.RunStart(
            time=self._time, dt_last_nonzero=self._dt_last_nonzero, resumed=self.resumed_from is not None,
            restarted=self.restarted_from is not None, recorded_every=self._recorded.get("output_every"),
            out_dir=self.out_dir, dt_estimate=self.resolved.dt_estimate, particles=self.solver.n, dim=self.pset.dim,
            open_boundaries=bool(self.solver.open), writes_files=self.writes_snapshots)

    def reached(self, t_end) -> bool:
        """Whether the simulated time has reached t_end [s] (to the tolerance of an output time)."""
        return run_rules.reached(t_end, self._time, self._dt_last_nonzero)

    def _callback(self, callback):
        def call(snap):
            self.last_snapshot = snap
            callback(self)
        return call

    def _run_loop(self, t_end, every, k_next, next_out, wall0, steps0, deadline):
        """The steps, host checks and outputs up to t_end; True where the wall-clock deadline stopped it first."""
        last_print, t0 = wall0, self._time
        if self._step == 0 and not self.snapshot_files and self.restarted_from is None:
            self._output()
        stopped = False
        while True:
            target = next_out
            k = 1 if self._dt <= 0 else int(min(self.check_every, max(1, math.ceil((target - self._time) / self._dt))))
            with wp.ScopedDevice(self.device):
                if target != self._target_on_device:
                    self.solver.set_target(target)
                    self._target_on_device = target
                self.solver.run_steps(k)
            self._sync_and_check()
            if self._reached(target):
                self._output()
                if target >= t_end:
                    break
                k_next += 1
                next_out = min(k_next * every, t_end)
            now = wall_clock()
            if not self.quiet and now - last_print > self.progress_interval:
                self._print_progress(now - wall0, self._step - steps0, t_end, t0=t0)
                last_print = now
            if deadline is not None and now >= deadline:
                stopped = True
                break
        if not self.quiet:
            self._print_progress(wall_clock() - wall0, self._step - steps0, t_end, final="stop" if stopped else "done")
        return stopped

    def _reached(self, target):
        remaining = target - self._time
        if remaining <= TARGET_TOL * max(self._dt_last_nonzero, 1e-30):
            return True
        if not self._dt <= 0.0:
            return False
        # The device skipped the last step (dt = 0).  Either it found the target reached (remaining <= TARGET_TOL of its
        # unclamped dt, which can be much larger than the last non-zero step when that one was clamped, and is the
        # only dt known right after a restart), or the step size itself collapsed to zero (an unbounded acceleration
        # or diffusivity).  Both used to loop for ever.
        dt_free = self._unclamped_dt()
        if remaining <= TARGET_TOL * dt_free * (1.0 + 1.0e-3):
            return True
        self._stalled(target)

    _LIMIT_NAMES = ("acoustic", "force", "viscous", "density-diffusion")

    def _dt_limits(self):
        return self.solver.scratch.dt_limits.numpy().astype(np.float64)

    def _unclamped_dt(self):
        """The step the device chose before clamping it to the output time (kernels/integrate.py compute_dt)."""
        m = self.model
        dt = float(np.min(self._dt_limits()))
        if m.dt is not None and m.dt > 0:
            dt = float(np.float32(m.dt))
        if m.dt_max is not None:
            dt = min(dt, float(np.float32(m.dt_max)))
        return dt

    def _stalled(self, target):
        lim = self.dt_limits()
        limits = ", ".join(f"{n} {v:.3g} s" for n, v in lim.items())
        path = self.guard.keep_last_good()  # the state did not change in the stalled steps: it is the last good one
        msg = (f"simulation stalled at t={self._time:.6g} s (step {self._step}): the time step collapsed to 0 "
               f"before the output time {target:.6g} s (limits: {limits}); an unbounded acceleration or diffusivity")
        if path:
            msg += f"\nlast good state written to {path}"
        self.status, self.status_message = "blew_up", msg
        raise SimulationBlowUp(msg, {"time step collapsed": {"limits": lim}}, path)

    def advance(self, n_steps: int, t_target: float = 1e30):
        """Advance exactly n_steps steps (no output), e.g. for benchmarks."""
        if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
            raise ConfigError(f"n_steps must be a whole number of steps >= 0, got {n_steps!r}")
        with wp.ScopedDevice(self.device):
            self.solver.set_target(t_target)
            self._target_on_device = t_target
            done = 0
            while done < n_steps:
                k = min(self.check_every, n_steps - done)
                self.solver.run_steps(k)
                if self._sync_and_check():  # False: the batch was undone (the Verlet list grown), repeated here
                    done += k
        return self

    # ------------------------------------------------------------------ checks
    _dt_last_nonzero = 0.0
    _target_on_device = None

    def _sync_and_check(self):
        """The host check after a batch of steps: time, step and dt from the device, the guard's checks (a
        blow-up, a list overflow), the open-boundary update, the reorder, and the guard's backup of the state."""
        sc = self.solver.scratch
        self._time = float(sc.time.numpy()[0])
        self._step = int(sc.step.numpy()[0])
        dt = float(sc.dt.numpy()[0])
        self._dt = dt
        if dt > 0:
            self._dt_last_nonzero = dt
        try:
            undone = self.guard.check(self._dt or self._dt_last_nonzero)
        except SimulationBlowUp as e:
            self.status, self.status_message = "blew_up", str(e)
            raise
        if undone is not None:  # the guard restored the batch's start (time and step with it) to repeat it
            self._note(undone)
            return False
        if self.solver.open:
            self._open_boundary_update()
        every = self.performance.reorder_every
        if every > 0 and (self._last_reorder is None or self._step - self._last_reorder >= every):
            with wp.ScopedDevice(self.device):
                self.solver.reorder()  # a good state, so the backup below is taken in the new order
            self._last_reorder = self._step
        self._backup()
        return True

    def _backup(self):
        self.guard.backup(self._time, self._step, {"n_fluid": self._n_fluid, "ob_totals": dict(self.ob_totals)})

    def _restored(self, time, step, host):
        """The host-side state that goes with a restored device state (RunGuard's on_restore)."""
        self._time, self._step = time, step
        self._n_fluid, self.ob_totals = host["n_fluid"], dict(host["ob_totals"])

    def _save_last_good(self):
        """out_dir/last_good.h5 of the current state (RunGuard's save_last_good); None without out_dir."""
        if self.out_dir is None:
            return None
        return self.save(os.path.join(self.out_dir, "last_good.h5"))

    @property
    def last_good_path(self):
        """last_good.h5 where a blow-up or stall kept the last good state (None before one)."""
        return self.guard.last_good_path

    def _open_boundary_update(self):
        try:
            with wp.ScopedDevice(self.device):
                upd = self.solver.open_boundary_update()
        except CapacityError as e:
            self._restored(*self.guard.restore())
            path = self.guard.keep_last_good()
            msg = str(e) + (f"\nlast good state written to {path}" if path else "")
            self.status, self.status_message = "blew_up", msg
            raise CapacityError(msg, {"capacity": self.solver.capacity}, path) from None
        self._n_fluid = upd["n_fluid"]
        for k in ("mass_in", "mass_out", "mass_back", "mass_deleted"):
            self.ob_totals[k + "_total"] += upd[k]
            prev = list(self.ob_totals.get(k + "_by_phase") or [0.0] * len(upd[k + "_by_phase"]))
            self.ob_totals[k + "_by_phase"] = [a + b for a, b in zip(prev, upd[k + "_by_phase"], strict=True)]
        self.ob_last = upd
        if upd["left_domain"]:
            self._note(f"t={self._time:.6g} s: {upd['left_domain']} fluid particle(s) past the domain box removed as "
                       "outflow (counted in mass_out_total)")

    def _note(self, text):
        """Something the run did on its own: kept in notes (the summary's), printed unless quiet."""
        self.notes.append(text)
        if not self.quiet:
            print(f"[warp-sph] note: {text}", flush=True)

    # ------------------------------------------------------------------ output
    def snapshot(self, order: str = "id") -> dict:
        """Current state as numpy arrays (the fields of warp_sph/snapshot.py FIELDS, positions with dim components)
        plus time, step and metadata.  order "id": particles in id order (fluid first, then walls), as in the HDF5
        files; "solver": the order the solver keeps them in on the device, which saves the reorder (seconds per
        output at millions of particles) where only sums over the particles are wanted."""
        if order not in ("id", "solver"):
            raise ConfigError(f"snapshot: order must be 'id' or 'solver', got {order!r}")
        return state_snapshot(self.solver, self.device, self.pset, order, self._time, self._step, self._n_fluid,
                              self.resolved.phases, self.ob_totals)

    def save(self, path):
        """Write the current state to `path` (an HDF5 snapshot a restart can continue from)."""
        ensure_dir(os.path.dirname(os.path.abspath(os.fspath(path))), "save: the folder of path")
        snap = self.snapshot()
        snap["output_index"] = self._snapshot_base + len(self.snapshot_files) - 1  # a restart continues after it
        snap.update(self._run_attrs())
        write_snapshot(path, snap, json.dumps(self.model.to_dict()))
        return path

    def save_checkpoint(self, path):
        """A restart file of the current state (what run() writes at its wall limit): a snapshot that also records
        the run's output interval, end time and last step, so that resuming from it continues the output series
        and the host checks of the uninterrupted run."""
        return self.save(path)

    def _run_attrs(self) -> dict:
        """What a restart file records of the run beside the state (HDF5 attributes; see io/hdf5.py)."""
        out = {"dt_last": self._dt, "dt_last_nonzero": self._dt_last_nonzero, "next_id": int(self.solver.next_id)}
        if self._every is not None:
            out["output_every"] = float(self._every)
        if self._t_end is not None:
            out["t_end"] = float(self._t_end)
        if self._scene_arguments is not None:
            out["scene_arguments"] = json.dumps(self._scene_arguments)
        return out

    def _output(self):
        """One output time: a snapshot to every sink (none: nothing is assembled).  Where every sink takes the
        particles in any order (metrics that only sum), the id reorder is saved."""
        sinks = self._sinks + self._run_sinks
        if not self.guard.root_decides(bool(sinks)):
            return
        any_order = bool(sinks) and all(s.any_order for s in sinks)
        snap = self.snapshot(order="solver" if any_order else "id")
        if snap is None:  # MPI: the output is rank 0's
            return
        if self._hdf5 is not None:
            snap["output_index"] = self._hdf5.next_index
        for sink in sinks:
            sink.write(snap)

    def _print_progress(self, elapsed, steps, t_end, final=False, t0=None):
        rate = self.n_fluid * steps / max(elapsed, 1e-9)
        remaining_sim = max(t_end - self._time, 0.0)
        eta = ""
        if steps > 0 and not final and t0 is not None and self._time > t0:
            # from the simulated time per wall second so far (the last step may be a short one onto an output time)
            eta = f"  ETA {_fmt_dur(remaining_sim * elapsed / (self._time - t0))}"
        tag = (final if isinstance(final, str) else "done") if final else "run "
        print(f"[warp-sph] {tag} t={self._time:.5g}/{t_end:.5g} s  step {self._step}  dt={self._dt_last_nonzero:.3e} s  "
              f"{rate:.3e} particle-steps/s{eta}", file=sys.stderr, flush=True)

    # ------------------------------------------------------------------ summary
    @property
    def t_end(self):
        """The end time of the run (None before run())."""
        return self._t_end

    @property
    def output_every(self):
        return self._every

    def summary(self) -> dict:
        return run_summary(self)

    def write_summary(self, path=None, status=None, message=None):
        """Write summary() as JSON (default out_dir/summary.json); status/message override the recorded ones."""
        return write_summary_json(self.summary(), path, self.out_dir, status, message)


def _fmt_dur(s):
    s = int(s)
    return f"{s // 3600:02d}:{(s % 3600) // 60:02d}:{s % 60:02d}"
