"""`warp-sph run`: the scene from the options (a resume takes the run's recorded scene arguments), the run folder under
its lock, then a Simulation whose rules speak the CLI's option names (warp_sph/run_rules.py: the folder options, a
resume's scene, model and output times, the end time, the step and output limits; a Python script gets the same
rules from Simulation).  What only the command line has is here: the banner, the USD sink (--usd), the exit codes,
the command that resumes a run stopped at its wall limit or interrupted."""
from __future__ import annotations

import json
import os
import shlex
import sys

from warp_sph import run_rules, scenes
from warp_sph.errors import ConfigError, SimulationBlowUp
from warp_sph.io.atomic import ensure_dir
from warp_sph.io.run_dir import RunLock, check_out_dir, check_restart_folder, latest_restart_point, restart_attrs

from .common import (
    CLI_NAMES,
    EXIT_BLOWUP,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_TERMINATED,
    PROG,
    Terminated,
    default_device,
    print_usd,
)
from .values import finite, performance_settings, positive, split_settings


def cmd_run(args) -> int:
    """`warp-sph run`: checks the options, takes the lock of --out (RunLock) and runs (_run_in)."""
    from warp_sph.device import resolve_device

    name = args.scene
    scenes.module(name)  # ConfigError for an unknown scene
    out_dir = args.out if args.out is not None else os.path.join("runs", name)
    run_rules.check_folder_options(out_dir, args.resume, args.restart, args.overwrite, CLI_NAMES)
    wall_limit = positive("--wall-limit", args.wall_limit) if args.wall_limit is not None else None
    if args.device is not None:
        resolve_device(args.device)  # an unknown or absent device, before anything is written
    if args.overwrite:
        _check_arguments(args)  # a bad --set or value refused before --overwrite deletes anything
    lock = _on_root(lambda: _take_folder(args, out_dir))
    try:
        return _run_in(args, out_dir, wall_limit)
    finally:
        if lock is not None:
            lock.release()


def _check_arguments(args):
    """The options that need no run folder, checked as _run_in will read them (ConfigError naming the option); a new
    run (no --restart) also builds its scene's model and parameters."""
    model_over, params = split_settings(args.scene, args.set)
    performance_settings(args.perf)
    for opt, value in (("--t-end", args.t_end), ("--output-every", args.output_every)):
        if value is not None:
            positive(opt, value)
    _capacity(args.capacity)
    resolution = positive("--resolution", args.resolution) if args.resolution is not None else None
    if args.restart is None:
        _load_scene(args.scene, resolution, model_over, params)


def _take_folder(args, out_dir):
    """The lock of out_dir, then the folder rule (under its lock: --overwrite deletes files)."""
    ensure_dir(out_dir, "--out")
    lock = RunLock(out_dir, "--out").acquire()
    try:
        if args.restart is not None:
            check_restart_folder(out_dir, _restart_file(args.restart), overwrite=args.overwrite,
                                 names=CLI_NAMES.folder)
        elif not args.resume:
            check_out_dir(out_dir, overwrite=args.overwrite, names=CLI_NAMES.folder)
    except BaseException:
        lock.release()
        raise
    return lock


def _restart_file(path):
    """--restart's file: an existing, readable snapshot (a ConfigError naming it otherwise: a corrupt file, checked
    by its checksums and values, is refused before anything is written)."""
    from warp_sph.io.hdf5 import read_restart

    read_restart(path)
    return path


def _on_root(fn):
    """fn() on this process, or under MPI on rank 0 only (which writes the output), its ConfigError raised on every
    rank alike (an error on one rank alone would leave the others waiting)."""
    from warp_sph.parallel import world_size_from_env

    if world_size_from_env() <= 1:
        return fn()
    from warp_sph.parallel.comm import world

    comm = world()
    result, error = None, None
    if comm.rank == 0:
        try:
            result = fn()
        except ConfigError as e:
            error = str(e)
    error = comm.bcast(error, root=0)
    if error is not None:
        raise ConfigError(error)
    return result


# ---------------------------------------------------------------------------------------------- the scene
def _resume_record(out_dir):
    """(path, attributes) of the file a --resume continues from, or (None, {}) where out_dir holds no run yet."""
    path = latest_restart_point(out_dir, warn=False)  # the Simulation says which files it skipped
    return (path, restart_attrs(path) or {}) if path is not None else (None, {})


def _resumed_arguments(name, record, resolution, model_over, params):
    """The scene arguments of a resumed run: those recorded in the run's restart file, which the options given
    may repeat but not change (run_rules' checks, before the scene is built; a ConfigError names the option)."""
    path, attrs = record
    where = f"--resume {path}"
    run_rules.check_same_scene_name(where, attrs.get("scene"), name)
    run_rules.check_same_model(where, json.loads(attrs.get("model", "{}")), model_over, CLI_NAMES, partial=True)
    rec = json.loads(attrs["scene_arguments"]) if "scene_arguments" in attrs else None
    if rec is None:  # a snapshot written before the scene's arguments were recorded: the options as given
        return resolution, model_over, params
    run_rules.check_same_arguments(where, rec, {"resolution": resolution, "parameters": params}, CLI_NAMES,
                                   partial=True)
    return rec["resolution"], dict(rec["model"], **model_over), {**rec["parameters"], **params}


def _check_restart_parameters(path, params):
    """--restart with scene parameters: they must be those the snapshot's run was built with (a restart continues
    its particles); a snapshot that does not record them cannot take any."""
    from warp_sph.io.hdf5 import read_snapshot

    snap = read_snapshot(path)
    if "scene_arguments" not in snap:
        raise ConfigError(f"--restart {path}: the snapshot does not record its scene parameters, so --set "
                          f"{', '.join(sorted(params))} cannot be checked against them; a restart continues the "
                          "snapshot's particles and cannot change the scene's geometry: leave it out")
    # the comparison itself: Simulation (restart.py, run_rules.check_same_arguments), once the scene is built


def _load_scene(name, resolution, model, params):
    try:
        return scenes.load(name, resolution=resolution, model=model, **params)
    except (TypeError, ValueError, ArithmeticError) as e:  # ConfigError is a ValueError: passed on as it is
        if isinstance(e, ConfigError) or not params:
            raise
        given = ", ".join(f"{k}={v!r}" for k, v in params.items())
        raise ConfigError(f"scene {name!r} could not be built with --set {given}: {type(e).__name__}: {e}") from None


def _capacity(text):
    if text is None:
        return None
    capacity = positive("--capacity", text)
    if capacity != int(capacity):
        raise ConfigError(f"--capacity must be a whole number of particles, got {text!r}")
    return int(capacity)


# ---------------------------------------------------------------------------------------------- the run
def _run_in(args, out_dir, wall_limit) -> int:
    from warp_sph.device import resolve_device
    from warp_sph.simulation import wall_clock  # looked up at each call (tests replace it by a fake clock)

    name = args.scene
    mod = scenes.module(name)
    model_over, params = split_settings(name, args.set)
    performance = performance_settings(args.perf)
    record = _resume_record(out_dir) if args.resume else (None, {})
    resolution = positive("--resolution", args.resolution) if args.resolution is not None else None
    if record[0] is not None:
        resolution, scene_model, params = _resumed_arguments(name, record, resolution, model_over, params)
    else:
        scene_model = model_over
        if args.resume and not args.quiet:
            print(f"{PROG}: --resume: {out_dir} holds no run yet: starting it")
    rec = record[1]
    t_end = positive("--t-end", args.t_end) if args.t_end is not None else float(rec.get("t_end", mod.T_END))
    every = positive("--output-every", args.output_every) if args.output_every is not None else \
        float(rec.get("output_every", mod.OUTPUT_EVERY))
    t_end, every = float(t_end), float(every)
    device = args.device if args.device is not None else default_device()
    resolve_device(device)  # fail fast on an unknown or absent device
    if args.restart is not None and params:
        _check_restart_parameters(args.restart, params)
    scene = _load_scene(name, resolution, scene_model, params)
    sim, root = _simulation(args, scene, device, out_dir, performance, _capacity(args.capacity), model_over,
                            wall_limit)
    quiet = args.quiet or not root  # under MPI rank 0 prints and writes
    start_from = args.restart or getattr(sim, "resumed_from", None)
    plan = sim.plan(t_end, every)  # the run rules, in the CLI's names: refused here, before the banner
    if plan.finished:  # a resumed run that is finished: nothing to do, nothing written
        if not quiet:
            print(f"{PROG}: the run in {out_dir} is finished: it reached t={sim.time:.6g} s (t_end {t_end:.6g} s);"
                  " nothing to do (a larger --t-end continues it)")
        return EXIT_OK
    if args.restart is not None and not args.quiet and root:
        changed = f"; changed by --set: {', '.join(f'{k}={v!r}' for k, v in sorted(model_over.items()))}" \
            if model_over else ""
        print(f"{PROG}: --restart: continuing with the model stored in the snapshot{changed}")
    if not quiet:
        _print_banner(name, sim, device, plan, start_from, out_dir)
    usd = None
    if args.usd and root:  # the USD stage: a sink of the run (the core never imports the renderer)
        from warp_sph.render.usd import UsdRunWriter

        usd = sim.attach(UsdRunWriter(os.path.join(out_dir, "usd"), every, fmt=args.usd_format,
                                      q_iso=finite("--q", args.q), device=device, resume=start_from is not None))
    left = None if wall_limit is None else max(0.0, wall_limit - (wall_clock() - args.command_start))
    return _run_and_report(args, sim, out_dir, wall_limit, plan, left, usd, quiet)


def _simulation(args, scene, device, out_dir, performance, capacity, model_over, wall_limit):
    """(the Simulation of the run, whether this process prints and writes)."""
    from warp_sph.parallel import world_size_from_env
    from warp_sph.simulation import Simulation

    if world_size_from_env() > 1:  # launched by mpiexec/mpirun/srun: slab decomposition over the ranks (warp_sph/parallel)
        from warp_sph.parallel.driver import DistributedSimulation

        if args.resume or wall_limit is not None:
            raise ConfigError("--resume and --wall-limit are not supported under MPI yet (run on one process)")
        if performance is not None:
            raise ConfigError("--perf is not supported under MPI yet (run on one process)")
        sim = DistributedSimulation(scene, device=device, out_dir=out_dir, quiet=args.quiet, restart=args.restart,
                                    capacity=capacity, option_names=CLI_NAMES)
        return sim, sim.is_root
    # a restart continues with the model stored in the snapshot; --set Model fields change that model
    sim = Simulation(scene, device=device, out_dir=out_dir, quiet=args.quiet, restart=args.restart,
                     capacity=capacity, performance=performance,
                     restart_model=model_over if args.restart is not None else None,
                     overwrite=args.overwrite, resume=args.resume, option_names=CLI_NAMES)
    return sim, True


def _print_banner(name, sim, device, plan, start_from, out_dir):
    from warp_sph.device import device_description

    ps, model = sim.pset, sim.model
    start = f" from t={sim.time:.6g} s (step {sim.step_count}, {start_from})" if start_from else ""
    print(
        f"{PROG}: {name}: {sim.n_fluid} fluid + {ps.n_wall} wall particles"
        + (f" + {sim.solver.n - sim.n_fluid - ps.n_wall} inlet/outlet buffer (capacity {sim.solver.capacity})"
           if sim.solver.open else "")
        + f", dx={ps.dx:.4g} m, h={ps.h:.4g} m, "
        f"c0={model.c0:.4g} m/s, device {device_description(sim.device)}, "
        + (f"{sim.comm.size} MPI ranks (slabs along {'xyz'[sim.halo.axis]}, ghost layer {sim.halo.width:.4g} m), "
           if hasattr(sim, "halo") else "")
        + f"t_end={plan.t_end:.6g} s{start}, ~{plan.steps} steps (dt ~ {plan.dt:.3g} s, {plan.dt_limit}), "
        f"output to {out_dir}",
        flush=True,
    )


def _run_and_report(args, sim, out_dir, wall_limit, plan, left, usd, quiet) -> int:
    """sim.run to the plan's end time, the summary whatever happens, and the exit code."""
    try:
        sim.run(plan.t_end, output_every=plan.every, wall_limit=left)
    except SimulationBlowUp as e:
        sim.write_summary(status="blew_up", message=str(e))
        print(f"{PROG}: {e}", file=sys.stderr)
        return EXIT_BLOWUP
    except KeyboardInterrupt as e:
        what = "terminated (SIGTERM)" if isinstance(e, Terminated) else "interrupted"
        sim.write_summary(status="interrupted", message=f"{what} by the user")
        print(f"{PROG}: {what} at t={sim.time:.6g} s (step {sim.step_count}); the summary is written; resume from "
              f"the last snapshot with: {_resume_command(args, out_dir, wall_limit)}", file=sys.stderr)
        return EXIT_TERMINATED if isinstance(e, Terminated) else EXIT_INTERRUPTED
    except BaseException as e:
        try:
            sim.write_summary(status="failed", message=f"{type(e).__name__}: {e}")
        except Exception:  # the summary is best effort here; report the original error
            pass
        raise
    path = sim.write_summary()
    if sim.status == "wall_limit":
        if not quiet:
            print(f"{PROG}: stopped at the wall limit ({args.wall_limit} s) at t={sim.time:.6g} s of {plan.t_end:.6g} "
                  f"s (step {sim.step_count}); checkpoint {sim.checkpoint_path}, summary {path}; resume with: "
                  f"{_resume_command(args, out_dir, wall_limit)}")
        return EXIT_OK
    if not quiet:
        print(f"{PROG}: done: t={sim.time:.6g} s, {sim.step_count} steps ({sim.steps_run} this run) in "
              f"{sim.wall_seconds:.3g} s; {len(sim.snapshot_files)} snapshot(s) written and {path}")
        if usd is not None:
            print_usd(usd.summary())
    return EXIT_OK


def _resume_command(args, out_dir, wall_limit) -> str:
    cmd = [PROG, "run", args.scene, "--out", out_dir, "--resume"]
    if args.device is not None:
        cmd += ["--device", args.device]
    if args.t_end is not None:
        cmd += ["--t-end", str(args.t_end)]
    if wall_limit is not None:
        cmd += ["--wall-limit", str(args.wall_limit)]
    if args.capacity is not None:
        cmd += ["--capacity", str(args.capacity)]
    for kv in args.perf:
        cmd += ["--perf", kv]
    if args.usd:
        cmd += ["--usd", "--usd-format", args.usd_format, "--q", str(args.q)]
    if args.quiet:
        cmd.append("--quiet")
    return shlex.join(cmd)
