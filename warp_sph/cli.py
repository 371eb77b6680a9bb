"""Command-line interface: ``warp-sph list | run | validate | post | render``.

    warp-sph list
    warp-sph run dam_break_2d --resolution 80 --t-end 0.5 --set C_S=0 --set tank_length=4
    warp-sph run dam_break_2d --resolution 80 --restart runs/dam_break_2d/snapshot_00005.h5 --t-end 1.0
    warp-sph run dam_break_2d --resolution 80 --out runs/db --wall-limit 3500   # stops cleanly: checkpoint.h5
    warp-sph run dam_break_2d --out runs/db --resume --wall-limit 3500         # the next piece of the same run
    warp-sph validate hydrostatic --quick
    warp-sph run dam_break_3d --resolution 20 --usd          # USD stage in runs/dam_break_3d/usd/run.usdc
    warp-sph post runs/dam_break_3d --usd --q 200 --every 2  # the same afterwards, from the HDF5 snapshots
    warp-sph render runs/dam_break_3d --view all --frames last  # PNG frames in runs/dam_break_3d/render/

Exit codes: 0 success (also a run stopped at its --wall-limit), 1 validation failed (or an I/O or unexpected error
during a run), 2 bad usage or configuration (warp_sph.ConfigError: one line ``warp-sph: error: ...`` on stderr), 3 the
simulation blew up, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM).
"""
from __future__ import annotations

import argparse
import difflib
import importlib
import inspect
import math
import os
import signal
import sys
import warnings

PROG = "warp-sph"
EXIT_OK, EXIT_FAILED, EXIT_CONFIG, EXIT_BLOWUP, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 3, 130, 143
_TRUE = ("true", "yes", "on")
_FALSE = ("false", "no", "off")


class Terminated(KeyboardInterrupt):
    """SIGTERM (a batch system ending the job): handled as an interrupt, exit 143."""


def _raise_terminated(signum, frame):
    raise Terminated()


class _UsageError(Exception):
    """argparse usage error (reported in argparse's format, exit 2)."""


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message):  # argparse would call sys.exit; main() returns the code instead
        raise _UsageError(f"{self.format_usage()}{self.prog}: error: {message}")


# ---------------------------------------------------------------------------------------------- parsing helpers
def _config_error(msg):
    from warp_sph.errors import ConfigError

    return ConfigError(msg)


def _positive(option, text):
    """Parse a positive finite number given to `option` (int if it is written as one), else a ConfigError naming the
    option."""
    t = str(text).strip()
    try:
        val = int(t)
    except ValueError:
        try:
            val = float(t)
        except ValueError:
            raise _config_error(f"{option} must be a positive number, got {text!r}") from None
    if not math.isfinite(val) or val <= 0:
        raise _config_error(f"{option} must be a positive number, got {text!r}")
    return val


def parse_scene_value(text: str):
    """A scene parameter value: int, then float, then a boolean word, then comma-separated numbers (a tuple, for
    vector parameters such as dam_break_3d's column=0.4,0.6,0.6), else the string itself."""
    t = text.strip()
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    if t.lower() in _TRUE:
        return True
    if t.lower() in _FALSE:
        return False
    if "," in t:
        try:
            return tuple(float(c) for c in t.strip("()[]").split(","))
        except ValueError:
            pass
    return t


def scene_parameters(scene_name: str) -> dict:
    """The parameters (name -> default) that scene `scene_name` accepts through --set."""
    import warp_sph as ws

    sig = inspect.signature(ws.scenes.module(scene_name).build)
    return {
        k: (p.default if p.default is not inspect.Parameter.empty else None)
        for k, p in sig.parameters.items()
        if k not in ("resolution", "model_overrides") and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    }


def split_settings(scene_name: str, settings):
    """Split ``--set key=value`` strings into (Model overrides, scene parameters), values parsed."""
    from warp_sph.model import Model, coerce_model_value

    model_fields = Model.field_names()
    scene_params = scene_parameters(scene_name)
    # scene parameters that shadow a Model field of the same name (davinci_jet's phases=1|2)
    from warp_sph import scenes

    scene_first = set(getattr(scenes.module(scene_name), "SCENE_FIRST", ()))
    model, params = {}, {}
    for item in settings or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise _config_error(f"--set expects key=value, got {item!r}")
        if key in model_fields and key not in scene_first:  # the Model field wins, unless the scene says otherwise
            model[key] = coerce_model_value(key, value)
        elif key in scene_params:
            params[key] = parse_scene_value(value)
        else:
            close = difflib.get_close_matches(key, model_fields + list(scene_params), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise _config_error(
                f"--set {key}: unknown parameter {key!r}{hint}: it is neither a warp_sph.Model field nor a parameter "
                f"of scene {scene_name!r} (scene parameters: {', '.join(scene_params) or 'none'}; "
                f"Model fields: {', '.join(model_fields)})"
            )
    return model, params


def performance_settings(settings):
    """``--perf key=value`` strings as a warp_sph.Performance (None when there are none); values: true/false/none or
    numbers, each checked by Performance itself."""
    import dataclasses

    import warp_sph as ws

    if not settings:
        return None
    fields = [f.name for f in dataclasses.fields(ws.Performance)]
    kw = {}
    for item in settings:
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key:
            raise _config_error(f"--perf expects key=value, got {item!r}")
        if key not in fields:
            close = difflib.get_close_matches(key, fields, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise _config_error(f"--perf {key}: unknown setting{hint}; warp_sph.Performance fields: {', '.join(fields)}")
        low = value.lower()
        if low in ("true", "on", "yes"):
            kw[key] = True
        elif low in ("false", "off", "no"):
            kw[key] = False
        elif low in ("none", "auto"):
            kw[key] = None
        else:
            try:
                kw[key] = int(value)
            except ValueError:
                try:
                    kw[key] = float(value)
                except ValueError:
                    raise _config_error(f"--perf {key}: expected true, false, none or a number, got {value!r}") from None
    return ws.Performance(**kw)


def _one_line(msg) -> str:
    return " ".join(str(msg).split())


def _default_device():
    import warp as wp

    from warp_sph.device import init_warp

    init_warp()
    return "cuda" if wp.is_cuda_available() else "cpu"


# ---------------------------------------------------------------------------------------------- commands
def cmd_list(args) -> int:
    import warp_sph as ws

    rows = ws.scenes.describe()
    width = max(len(r[0]) for r in rows)
    for name, desc, res, t_end in rows:
        print(f"{name:<{width}}  resolution {res:<4}  t_end {t_end:<8.4g} s  {desc}")
        params = scene_parameters(name)
        if params:
            print(f"{'':<{width}}  parameters: " + ", ".join(f"{k}={v!r}" for k, v in params.items()))
    print(f"\nRun one with `{PROG} run SCENE [--resolution N] [--t-end T] [--set key=value]...`; keys are scene "
          "parameters or warp_sph.Model fields.")
    return EXIT_OK


def cmd_run(args) -> int:
    """`warp-sph run`: checks the options, takes the lock of --out (RunLock) and runs (_run_in)."""
    import warp_sph as ws
    from warp_sph.io.atomic import ensure_dir
    from warp_sph.io.run_dir import RunLock, check_out_dir, check_restart_folder

    name = args.scene
    ws.scenes.module(name)  # ConfigError for an unknown scene
    if args.resume and args.restart is not None:
        raise ws.ConfigError("--resume continues the run in --out from its latest snapshot or checkpoint; it "
                             "excludes --restart (which starts from a given snapshot)")
    if args.resume and args.overwrite:
        raise ws.ConfigError("--resume and --overwrite exclude each other (continue the run in --out, or replace it)")
    wall_limit = _positive("--wall-limit", args.wall_limit) if args.wall_limit is not None else None
    if args.device is not None:
        from warp_sph.device import resolve_device

        resolve_device(args.device)  # an unknown or absent device, before anything is written
    out_dir = args.out if args.out is not None else os.path.join("runs", name)

    def take_folder():  # the lock, then the folder rule (under its lock: --overwrite deletes files)
        ensure_dir(out_dir, "--out")
        lock = RunLock(out_dir, "--out").acquire()
        try:
            names = ("--out", "--overwrite", "--resume")
            if args.restart is not None:
                check_restart_folder(out_dir, _restart_file(args.restart), overwrite=args.overwrite, names=names)
            elif not args.resume:
                check_out_dir(out_dir, overwrite=args.overwrite, names=names)
        except BaseException:
            lock.release()
            raise
        return lock

    lock = _on_root(take_folder)
    try:
        return _run_in(args, out_dir, wall_limit)
    finally:
        if lock is not None:
            lock.release()


def _restart_file(path):
    """--restart's file: an existing, readable snapshot (a ConfigError naming it otherwise: a corrupt file, checked
    by its checksums and values, is refused before anything is written)."""
    from warp_sph.io.hdf5 import read_restart

    read_restart(path)
    return path


def _on_root(fn):
    """fn() on this process, or under MPI on rank 0 only (which writes the output), its ConfigError raised on every
    rank alike (an error on one rank alone would leave the others waiting)."""
    from warp_sph.errors import ConfigError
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


def _resume_record(out_dir):
    """(path, attributes) of the file a --resume continues from, or (None, {}) where out_dir holds no run yet."""
    from warp_sph.io.run_dir import latest_restart_point, restart_attrs

    path = latest_restart_point(out_dir, warn=False)  # the Simulation says which files it skipped
    return (path, restart_attrs(path) or {}) if path is not None else (None, {})


def _resume_settings(args, name, record, model_over, params):
    """The scene arguments of a resumed run: those recorded in the run's restart file, which the options given
    may repeat but not change (a ConfigError names the option that differs)."""
    import json

    from warp_sph.errors import ConfigError

    path, attrs = record
    where = f"--resume: the run in {os.path.dirname(path) or '.'} (recorded in {os.path.basename(path)})"
    if attrs.get("scene") != name:
        raise ConfigError(f"{where} is of scene {attrs.get('scene')!r}, not {name!r}")
    rec = json.loads(attrs["scene_arguments"]) if "scene_arguments" in attrs else None
    rec_model = json.loads(attrs.get("model", "{}"))
    norm = lambda v: json.loads(json.dumps(v, default=str))  # noqa: E731  (tuples as lists, as in the file)
    for k, v in model_over.items():
        if k in rec_model and norm(v) != rec_model[k]:
            raise ConfigError(f"{where} has {k}={rec_model[k]!r}; --set {k}={v!r} would change the model of a "
                              "resumed run (start a new run, or --restart from a snapshot, to change it)")
    if rec is None:  # a snapshot written before the scene's arguments were recorded: the options as given
        return args.resolution, model_over, params
    for k, v in params.items():
        if norm(v) != rec["parameters"].get(k):
            raise ConfigError(f"{where} has scene parameter {k}={rec['parameters'].get(k)!r}; --set {k}={v!r} "
                              "would change it (a resumed run keeps its scene)")
    resolution = rec["resolution"]
    if args.resolution is not None and _positive("--resolution", args.resolution) != resolution:
        raise ConfigError(f"{where} has resolution {resolution!r}; --resolution {args.resolution} would change it")
    if args.output_every is not None and "output_every" in attrs:
        val, old = float(_positive("--output-every", args.output_every)), float(attrs["output_every"])
        if abs(val - old) > 1e-12 * old:
            raise ConfigError(f"{where} has an output every {old:g} s; --output-every {args.output_every} would "
                              "change its output times (a resumed run writes the snapshots of the uninterrupted run)")
    return resolution, dict(rec["model"], **model_over), {**rec["parameters"], **params}


def _resume_command(args, out_dir, wall_limit) -> str:
    import shlex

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


def _run_in(args, out_dir, wall_limit) -> int:
    import warp_sph as ws
    from warp_sph.device import device_description, resolve_device
    from warp_sph.resolve import resolve
    from warp_sph.simulation import wall_clock

    name = args.scene
    mod = ws.scenes.module(name)
    model_over, params = split_settings(name, args.set)
    performance = performance_settings(args.perf)
    record = _resume_record(out_dir) if args.resume else (None, {})
    resolution = _positive("--resolution", args.resolution) if args.resolution is not None else None
    if record[0] is not None:
        resolution, scene_model, params = _resume_settings(args, name, record, model_over, params)
    else:
        scene_model = model_over
        if args.resume and not args.quiet:
            print(f"{PROG}: --resume: {out_dir} holds no run yet: starting it")
    rec = record[1]
    t_end = _positive("--t-end", args.t_end) if args.t_end is not None else float(rec.get("t_end", mod.T_END))
    every = _positive("--output-every", args.output_every) if args.output_every is not None else \
        float(rec.get("output_every", mod.OUTPUT_EVERY))
    t_end, every = float(t_end), float(every)
    device = args.device if args.device is not None else _default_device()
    resolve_device(device)  # fail fast on an unknown or absent device
    if args.restart is not None and params:
        _check_restart_parameters(args.restart, name, params)
    try:
        scene = ws.scenes.load(name, resolution=resolution, model=scene_model, **params)
    except (TypeError, ValueError, ArithmeticError) as e:  # ConfigError is a ValueError: passed on as it is
        if isinstance(e, ws.ConfigError) or not params:
            raise
        given = ", ".join(f"{k}={v!r}" for k, v in params.items())
        raise ws.ConfigError(f"scene {name!r} could not be built with --set {given}: {type(e).__name__}: {e}") from None
    capacity = None
    if args.capacity is not None:
        capacity = _positive("--capacity", args.capacity)
        if capacity != int(capacity):
            raise ws.ConfigError(f"--capacity must be a whole number of particles, got {args.capacity!r}")
        capacity = int(capacity)
    from warp_sph.parallel import world_size_from_env

    root = True
    if world_size_from_env() > 1:  # launched by mpiexec/mpirun/srun: slab decomposition over the ranks (warp_sph/parallel)
        from warp_sph.parallel.driver import DistributedSimulation

        if args.resume or wall_limit is not None:
            raise ws.ConfigError("--resume and --wall-limit are not supported under MPI yet (run on one process)")
        if performance is not None:
            raise ws.ConfigError("--perf is not supported under MPI yet (run on one process)")
        sim = DistributedSimulation(scene, device=device, out_dir=out_dir, quiet=args.quiet, restart=args.restart,
                                    capacity=capacity)
        root = sim.is_root
    else:
        # a restart continues with the model stored in the snapshot; --set Model fields change that model
        sim = ws.Simulation(scene, device=device, out_dir=out_dir, quiet=args.quiet, restart=args.restart,
                            capacity=capacity, performance=performance, restart_model=model_over if args.restart is not None else None,
                            overwrite=args.overwrite, resume=args.resume)
    quiet = args.quiet or not root  # under MPI rank 0 prints and writes
    ps = sim.pset
    start_from = args.restart or getattr(sim, "resumed_from", None)
    if args.resume and args.t_end is not None and sim.time - t_end > 1e-6 * abs(sim.time):
        raise ws.ConfigError(f"--t-end {t_end:g} s is before the time the run in {out_dir} has reached "
                             f"(t={sim.time:.6g} s): a larger --t-end continues it")
    if start_from is not None and sim.reached(t_end):
        if args.resume:  # a finished run: nothing to do, nothing written
            if not quiet:
                print(f"{PROG}: the run in {out_dir} is finished: it reached t={sim.time:.6g} s (t_end {t_end:.6g} s);"
                      " nothing to do (a larger --t-end continues it)")
            return EXIT_OK
        raise ws.ConfigError(f"--t-end {t_end:g} must exceed the restart snapshot time {sim.time:.6g} s")
    if args.restart is not None and not args.quiet and root:
        changed = f"; changed by --set: {', '.join(f'{k}={v!r}' for k, v in sorted(model_over.items()))}" \
            if model_over else ""
        print(f"{PROG}: --restart: continuing with the model stored in the snapshot{changed}")
    model = sim.model
    dt_est, dt_what = resolve(model, ps).dt_estimate  # before the run (docs/model.md#time-step; warp_sph/resolve.py)
    n_est = _check_step_count(t_end - sim.time, dt_est, dt_what)
    _check_output_count(t_end - sim.time, every, dt_est, sim.solver.n, ps.dim, quiet)
    if not quiet:
        start = f" from t={sim.time:.6g} s (step {sim.step_count}, {start_from})" if start_from else ""
        print(
            f"{PROG}: {name}: {sim.n_fluid} fluid + {ps.n_wall} wall particles"
            + (f" + {sim.solver.n - sim.n_fluid - ps.n_wall} inlet/outlet buffer (capacity {sim.solver.capacity})"
               if sim.solver.open else "")
            + f", dx={ps.dx:.4g} m, h={ps.h:.4g} m, "
            f"c0={model.c0:.4g} m/s, device {device_description(sim.device)}, "
            + (f"{sim.comm.size} MPI ranks (slabs along {'xyz'[sim.halo.axis]}, ghost layer {sim.halo.width:.4g} m), "
               if hasattr(sim, "halo") else "")
            + f"t_end={t_end:.6g} s{start}, ~{n_est} steps (dt ~ {dt_est:.3g} s, {dt_what}), output to {out_dir}",
            flush=True,
        )
    usd = None
    if args.usd and root:  # the USD stage: a sink of the run (the core never imports the renderer)
        from warp_sph.render.usd import UsdRunWriter

        usd = sim.attach(UsdRunWriter(os.path.join(out_dir, "usd"), every, fmt=args.usd_format,
                                      q_iso=_finite("--q", args.q), device=device, resume=start_from is not None))
    left = None if wall_limit is None else max(0.0, wall_limit - (wall_clock() - args.command_start))
    try:
        sim.run(t_end, output_every=every, wall_limit=left)
    except ws.SimulationBlowUp as e:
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
            print(f"{PROG}: stopped at the wall limit ({args.wall_limit} s) at t={sim.time:.6g} s of {t_end:.6g} s "
                  f"(step {sim.step_count}); checkpoint {sim.checkpoint_path}, summary {path}; resume with: "
                  f"{_resume_command(args, out_dir, wall_limit)}")
        return EXIT_OK
    if not quiet:
        print(f"{PROG}: done: t={sim.time:.6g} s, {sim.step_count} steps ({sim.steps_run} this run) in "
              f"{sim.wall_seconds:.3g} s; {len(sim.snapshot_files)} snapshot(s) written and {path}")
        if usd is not None:
            _print_usd(usd.summary())
    return EXIT_OK


MAX_OUTPUTS = 100_000  # snapshot files one run may write (a mistyped --output-every, not a wish)
WARN_OUTPUTS = 1_000


MAX_STEPS = 1_000_000_000  # steps one run may take (a mistyped --t-end or dt, not a wish)


def _check_step_count(span, dt_est, dt_what) -> int:
    """The estimated step count of the run; refused beyond MAX_STEPS (naming --t-end and the step size)."""
    n = span / dt_est if dt_est > 0 else math.inf
    if not n <= MAX_STEPS:
        raise _config_error(f"the run would take ~{n:.3g} steps ({span:.6g} s at dt ~ {dt_est:.3g} s, {dt_what}); "
                            f"the limit is {MAX_STEPS:,} steps: choose a smaller --t-end (or a larger dt)")
    return int(math.ceil(n))


def _check_output_count(span, every, dt_est, n_particles, dim, quiet):
    """--output-every against the run: refused beyond MAX_OUTPUTS files, warned about beyond WARN_OUTPUTS or where
    outputs come closer than the time step (each then forces a step of its own), with the count and the size."""
    n_out = span / every + 1
    if n_out <= MAX_OUTPUTS + 1:
        n_out = int(math.ceil(span / every - 1e-9)) + 1
    per = n_particles * (4 * (dim * dim + 3 * dim + 12) + 24)  # bytes of one snapshot's datasets (io/hdf5.py)
    count = f"{n_out:,}" if isinstance(n_out, int) else f"~{n_out:.3g}"
    size = f"{count} snapshot files of ~{per / 1e6:.3g} MB ({n_out * per / 1e9:.3g} GB in all)"
    if n_out > MAX_OUTPUTS:
        raise _config_error(f"--output-every {every:g} s would write {size}; the limit is {MAX_OUTPUTS:,} files: "
                            "choose a larger --output-every")
    close = every < dt_est
    if (n_out > WARN_OUTPUTS or close) and not quiet:
        why = f", closer than the time step (~{dt_est:.3g} s): each output forces a step of its own" if close else ""
        print(f"{PROG}: warning: --output-every {every:g} s writes {size}{why}", file=sys.stderr)


def _check_restart_parameters(path, name, params):
    """--restart with scene parameters: they must be those the snapshot's run was built with (a restart continues
    its particles); a snapshot that does not record them cannot take any."""

    from warp_sph.errors import ConfigError
    from warp_sph.io.hdf5 import read_snapshot

    snap = read_snapshot(path)
    if "scene_arguments" not in snap:
        raise ConfigError(f"--restart {path}: the snapshot does not record its scene parameters, so --set "
                          f"{', '.join(sorted(params))} cannot be checked against them; a restart continues the "
                          "snapshot's particles and cannot change the scene's geometry: leave it out")
    # the comparison itself: Simulation (_check_same_scene), once the scene is built


def _finite(option, text):
    try:
        val = float(text)
    except (TypeError, ValueError):
        raise _config_error(f"{option} must be a number, got {text!r}") from None
    if not math.isfinite(val):
        raise _config_error(f"{option} must be a finite number, got {text!r}")
    return val


def _print_usd(s):
    if s.get("frames"):
        print(f"{PROG}: USD {s['top']}: {s['frames']} frame(s), {s['bytes'] / 1e6:.4g} MB, "
              f"{s['bytes_per_particle_frame']:.1f} B per particle per frame; per frame {s['surfaces_s_per_frame']:.3g} s "
              f"iso-surfaces + {s['usd_s_per_frame']:.3g} s USD")


def cmd_post(args) -> int:
    from warp_sph.render.post import post_run

    every = _positive("--every", args.every)
    if not isinstance(every, int):
        raise _config_error(f"--every must be a positive integer, got {args.every!r}")
    device = args.device if args.device is not None else _default_device()
    ftle = None if args.ftle is None else _finite("--ftle", args.ftle)
    ftle_iso = None if args.ftle_iso is None else _finite("--ftle-iso", args.ftle_iso)
    s = post_run(args.run_dir, q_iso=_finite("--q", args.q), usd=args.usd, every=every, device=device,
                 fmt=args.usd_format, recompute=args.recompute, quiet=args.quiet, ftle=ftle, ftle_iso=ftle_iso)
    if not args.quiet:
        print(f"{PROG}: post {args.run_dir}: {s['snapshots']} snapshot(s), diagnostics {s['diagnostics_s_per_frame']:.3g} s "
              f"per frame; XDMF {s['xdmf']}")
        _print_usd(s)
        if ftle is not None:
            print(f"{PROG}: post: {s['ftle_dataset']} over T = {ftle:g} s added to {len(s['ftle_frames'])} snapshot(s)"
                  + (f", max {s['ftle_max']:.4g} 1/s" if s["ftle_max"] is not None else "")
                  + (f"; {len(s['ftle_skipped'])} without a snapshot at t + T" if s["ftle_skipped"] else "")
                  + (f"; {len(s['ftle_meshes'])} FTLE iso-surface(s) in {args.run_dir}/usd" if s["ftle_meshes"] else ""))
        if args.usd and s.get("q_max") is not None and s["q_max"] < s["q_iso"]:
            print(f"{PROG}: post: no Q = {s['q_iso']:g} 1/s^2 surface in any frame: Q in the fluid reaches at most "
                  f"{s['q_max']:.3g} 1/s^2 at a particle; choose --q well below that (the surface is drawn on the "
                  "kernel-smoothed field; the default suits the davinci_jet)")
    return EXIT_OK


def _vector(option, text, n=3):
    try:
        vals = tuple(float(c) for c in str(text).strip("()[] ").split(","))
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise _config_error(f"{option} must be {n} comma-separated numbers, got {text!r}")
    return vals


def _positive_int(option, text):
    val = _positive(option, text)
    if not isinstance(val, int):
        raise _config_error(f"{option} must be a positive integer, got {text!r}")
    return val


def cmd_render(args) -> int:
    from warp_sph.render.raycast import Camera
    from warp_sph.render.views import RenderOptions, render_run

    camera = None
    if args.eye is not None or args.look_at is not None:
        if args.eye is None or args.look_at is None:
            raise _config_error("--eye and --look-at must be given together")
        fov = _positive("--fov", args.fov) if args.fov is not None else 0.0  # 0: fitted to the scene
        camera = Camera(_vector("--eye", args.eye), _vector("--look-at", args.look_at),
                        _vector("--up", args.up) if args.up else (0.0, 0.0, 1.0), float(fov))
    vrange = _vector("--range", args.range, 2) if args.range is not None else None
    views = [v.strip() for item in (args.view or ["all"]) for v in item.split(",") if v.strip()]
    opts = RenderOptions(width=_positive_int("--width", args.width), height=_positive_int("--height", args.height),
                         samples=_positive_int("--samples", args.samples), cmap=args.cmap, style=args.style,
                         q_iso=_finite("--q", args.q),
                         device=args.device if args.device is not None else _default_device(), camera=camera,
                         shadows=args.shadows, vrange=vrange)
    s = render_run(args.run_dir, views, args.frames, args.out, opts, source=args.source, quiet=args.quiet)
    if not args.quiet:
        per = ", ".join(f"{v} {t:.3g} s" for v, t in s["seconds"].items())
        print(f"{PROG}: render {args.run_dir}: {len(s['files'])} PNG file(s) from {len(s['frames'])} frame(s) "
              f"({s['source']}); per frame: {per}")
    return EXIT_OK


def _fmt(v):
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def cmd_validate(args) -> int:
    import warp_sph as ws
    from warp_sph.device import resolve_device

    device = args.device if args.device is not None else _default_device()
    resolve_device(device)
    try:
        validation = importlib.import_module("warp_sph.validation")  # lazily: it imports every scene
    except ImportError as e:
        raise ws.ConfigError(
            f"the validation suite is not available (cannot import warp_sph.validation: {e})") from None
    results = validation.run_cases(args.cases or None, device=device, quick=args.quick)
    if not results:
        print(f"{PROG}: no validation case was run", file=sys.stderr)
        return EXIT_FAILED
    width = max(12, max(len(str(r.get("case", "?"))) for r in results))
    print(f"{'case':<{width}}  result  details")
    n_fail = 0
    for r in results:
        ok = bool(r.get("passed"))
        n_fail += not ok
        details = []
        checks = r.get("checks")
        if checks:  # [{"check", "value", "op", "limit", "ok"}]
            for c in checks:
                mark = "" if c.get("ok", True) else "  <-- FAIL"
                details.append(f"{c.get('check')} = {_fmt(c.get('value'))} (need {c.get('op')} {_fmt(c.get('limit'))})"
                               f"{mark}")
        else:
            tol = r.get("tolerances") or {}
            for k, v in (r.get("metrics") or {}).items():
                details.append(f"{k} = {_fmt(v)}" + (f" (tolerance {_fmt(tol[k])})" if k in tol else ""))
        first, rest = (details[0], details[1:]) if details else ("", [])
        print(f"{str(r.get('case', '?')):<{width}}  {'PASS' if ok else 'FAIL':<6}  {first}")
        for d in rest:
            print(f"{'':<{width}}  {'':<6}  {d}")
    print(f"{len(results) - n_fail}/{len(results)} passed")
    return EXIT_FAILED if n_fail else EXIT_OK


def cmd_bench(args) -> int:
    """`warp-sph bench accuracy`: benchmarks/accuracy/accuracy.py of the source checkout (benchmarks/ is not installed)."""
    import importlib.util

    from warp_sph.errors import ConfigError

    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "benchmarks", "accuracy", "accuracy.py")
    if not os.path.exists(path):
        raise ConfigError(f"bench {args.benchmark}: {path} not found (the benchmarks need a source checkout)")
    spec = importlib.util.spec_from_file_location("warp_sph_bench_accuracy", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    about = mod.__doc__.split("\n\n")[0].replace("\n", " ")  # the module docstring's first paragraph
    ap = _ArgumentParser(prog=f"{PROG} bench {args.benchmark}", description=about)
    mod.add_arguments(ap)  # one definition of the options: the benchmark's own
    try:
        a = ap.parse_args(args.options)
    except SystemExit as e:  # --help
        return int(e.code or 0) if not isinstance(e.code, str) else EXIT_CONFIG
    if a.device is None:
        a.device = _default_device()
    return mod.main_args(a)


# ---------------------------------------------------------------------------------------------- entry point
def build_parser() -> argparse.ArgumentParser:
    p = _ArgumentParser(prog=PROG, description="delta-LES-SPH fluid solver in NVIDIA Warp")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_ArgumentParser)
    sub.required = True
    sub.add_parser("list", help="list the scenes with their default resolution and end time")
    r = sub.add_parser("run", help="run a scene (HDF5 snapshots and summary.json in --out)")
    r.add_argument("scene", metavar="SCENE", help="scene name (see `warp-sph list`)")
    r.add_argument("--device", help="cpu, cuda or cuda:N (default: cuda if available, else cpu)")
    r.add_argument("--resolution", metavar="N", help="scene resolution (scene-specific, see `warp-sph list`)")
    r.add_argument("--t-end", metavar="T", help="end time [s] (default: the scene's)")
    r.add_argument("--out", metavar="DIR", help="output folder (default: runs/SCENE)")
    r.add_argument("--output-every", metavar="T", help="snapshot interval [s] (default: the scene's)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a warp_sph.Model field or a scene parameter (repeatable)")
    r.add_argument("--perf", action="append", default=[], metavar="KEY=VALUE",
                   help="a speed setting, a warp_sph.Performance field (repeatable; e.g. neighbour_list=false); "
                        "results do not depend on it beyond round-off")
    r.add_argument("--restart", metavar="SNAP.h5", help="continue from a snapshot (its time and step)")
    r.add_argument("--resume", action="store_true",
                   help="continue the run in --out from its latest snapshot or checkpoint (same scene, resolution, "
                        "--set and model; summary.json covers all pieces); a finished run is left as it is")
    r.add_argument("--overwrite", action="store_true",
                   help="replace the run that --out holds (its snapshots, summary, checkpoint, XDMF, usd/, render/)")
    r.add_argument("--wall-limit", metavar="SECONDS",
                   help="stop cleanly at this wall-clock time from the start of the command: checkpoint.h5 and the "
                        "summary are written, exit 0; --resume continues")
    r.add_argument("--quiet", action="store_true", help="print errors only")
    r.add_argument("--capacity", metavar="N", help="particle slots on the device (open boundaries; default: the "
                   "scene's, else 1.5 x the initial count + 1024)")
    r.add_argument("--usd", action="store_true", help="write a USD stage during the run (OUT/usd/run.usdc)")
    r.add_argument("--usd-format", choices=("usdc", "usda"), default="usdc", help="USD file format (default usdc)")
    r.add_argument("--q", default="200", metavar="Q", help="Q iso-surface value [1/s^2] (default 200)")
    v = sub.add_parser("validate", help="run validation cases against analytic or published results")
    v.add_argument("cases", nargs="*", metavar="CASE", help="cases to run (default: all)")
    v.add_argument("--device", help="cpu, cuda or cuda:N (default: cuda if available, else cpu)")
    v.add_argument("--quick", action="store_true", help="smaller, shorter versions of the cases")
    b = sub.add_parser("bench", help="benchmarks: `bench accuracy` = error vs wall time over resolutions and variants")
    b.add_argument("benchmark", choices=("accuracy",), help="accuracy: JSON + PNG/SVG charts in --out")
    b.add_argument("options", nargs=argparse.REMAINDER, metavar="...",
                   help="the benchmark's own options (`warp-sph bench accuracy --help`: --device, --quick, --tiny, "
                        "--out, --case, --variant, --warm-jobs)")
    q = sub.add_parser("post", help="post-process a run's snapshots: Q/vorticity, XDMF sidecar, USD (--usd)")
    q.add_argument("run_dir", metavar="RUN_DIR", help="the run's output folder (snapshot_*.h5)")
    q.add_argument("--q", default="200", metavar="Q", help="Q iso-surface value [1/s^2] (default 200)")
    q.add_argument("--usd", action="store_true", help="write the USD stage (RUN_DIR/usd/run.usdc)")
    q.add_argument("--usd-format", choices=("usdc", "usda"), default="usdc", help="USD file format (default usdc)")
    q.add_argument("--every", default="1", metavar="N", help="every N-th snapshot (default 1)")
    q.add_argument("--device", help="cpu, cuda or cuda:N (default: cuda if available, else cpu)")
    q.add_argument("--recompute", action="store_true", help="recompute Q/vorticity even where stored")
    q.add_argument("--ftle", metavar="T", help="add the FTLE over the window T [s] (dataset ftle; T < 0: backward, "
                                               "dataset ftle_backward) to each snapshot that has one at t + T")
    q.add_argument("--ftle-iso", metavar="S", help="with --ftle, 3D: write usd/ftle_K.usdc, the FTLE = S [1/s] "
                                                   "iso-surface of each such snapshot")
    q.add_argument("--quiet", action="store_true", help="print errors only")
    g = sub.add_parser("render", help="render a run's frames to PNG: iso-surfaces, slices, air, Leonardo top view")
    g.add_argument("run_dir", metavar="RUN_DIR", help="the run's output folder (snapshot_*.h5 and/or usd/run.usdc)")
    g.add_argument("--view", action="append", metavar="VIEW",
                   help="iso, slice, air, leonardo or all (repeatable or comma-separated; default all)")
    g.add_argument("--style", choices=("shaded", "leonardo"), default="shaded",
                   help="drawing style of the iso and air views (default shaded)")
    g.add_argument("--frames", default="all", metavar="SEL",
                   help="all, first, last, K, K1,K2,... or A:B[:S] (snapshot indices; default all)")
    g.add_argument("--device", help="cpu, cuda or cuda:N (default: cuda if available, else cpu)")
    g.add_argument("--width", default="1920", metavar="PX", help="image width (default 1920)")
    g.add_argument("--height", default="1080", metavar="PX", help="image height (default 1080)")
    g.add_argument("--samples", default="1", metavar="N", help="rays per pixel (antialiasing; default 1)")
    g.add_argument("--cmap", choices=("viridis", "coolwarm", "jet", "grey", "sepia"),
                   help="colour map (default: viridis for |u|, coolwarm for vorticity)")
    g.add_argument("--range", metavar="LO,HI", help="colour range (default: from the frame's data)")
    g.add_argument("--q", default="200", metavar="Q", help="Q iso-surface value [1/s^2] (default 200; HDF5 source)")
    g.add_argument("--source", choices=("auto", "usd", "hdf5"), default="auto",
                   help="geometry from the USD stage or the snapshots (default: usd if RUN_DIR/usd exists)")
    g.add_argument("--eye", metavar="X,Y,Z", help="camera position [m] (with --look-at)")
    g.add_argument("--look-at", metavar="X,Y,Z", help="camera target [m]")
    g.add_argument("--up", metavar="X,Y,Z", help="camera up vector (default 0,0,1)")
    g.add_argument("--fov", metavar="DEG", help="vertical field of view [deg] (default: fitted to the scene)")
    g.add_argument("--shadows", action="store_true", help="cast shadows (one more ray per hit)")
    g.add_argument("--out", metavar="DIR", help="output folder (default RUN_DIR/render)")
    g.add_argument("--quiet", action="store_true", help="print errors only")
    return p


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"{PROG}: warning: {_one_line(message)}", file=sys.stderr)


def _what_was_done(command) -> str:
    """What an interrupted command leaves behind (every file is replaced whole, so none is half-written)."""
    if command == "post":
        return (" during post: the snapshots and USD frames finished so far hold their results, the others are as "
                "they were (each file is replaced whole); run the command again to finish")
    if command == "render":
        return " during render: the PNG frames written so far are complete; run the command again to finish"
    return ""


def main(argv=None) -> int:
    """Run the CLI with `argv` (default sys.argv[1:]); returns the exit code."""
    from warp_sph.simulation import wall_clock

    _command_start = wall_clock()  # --wall-limit counts from here
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as e:
        print(str(e), file=sys.stderr)
        return EXIT_CONFIG
    except SystemExit as e:  # --help
        return int(e.code or 0) if not isinstance(e.code, str) else EXIT_CONFIG

    from warp_sph.errors import ConfigError, SimulationBlowUp

    commands = {"list": cmd_list, "run": cmd_run, "validate": cmd_validate, "post": cmd_post, "render": cmd_render,
                "bench": cmd_bench}
    args.command_start = _command_start
    old_term = None
    if args.command in ("run", "post", "render"):  # a batch system's SIGTERM: handled like Ctrl-C, exit 143
        try:
            old_term = signal.signal(signal.SIGTERM, _raise_terminated)
        except ValueError:  # not the main thread
            pass
    try:
        with warnings.catch_warnings():  # a scene's warnings (e.g. fluid outside the walls) as one line each
            warnings.showwarning = _show_warning
            return commands[args.command](args)
    except ConfigError as e:
        print(f"{PROG}: error: {_one_line(e)}", file=sys.stderr)
        return EXIT_CONFIG
    except _UsageError as e:  # a command's own options (bench)
        print(str(e), file=sys.stderr)
        return EXIT_CONFIG
    except SimulationBlowUp as e:  # from a command other than run (e.g. a validation case)
        print(f"{PROG}: {e}", file=sys.stderr)
        return EXIT_BLOWUP
    except KeyboardInterrupt as e:
        what = "terminated (SIGTERM)" if isinstance(e, Terminated) else "interrupted"
        print(f"{PROG}: {what}{_what_was_done(args.command)}", file=sys.stderr)
        return EXIT_TERMINATED if isinstance(e, Terminated) else EXIT_INTERRUPTED
    except OSError as e:  # disk full, permissions... while writing output
        print(f"{PROG}: error: {_one_line(e)}", file=sys.stderr)
        return EXIT_FAILED
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)


if __name__ == "__main__":
    sys.exit(main())
