"""The rules of a run, in one place: Simulation (the Python API) and the CLI call these same functions, so a script
gets the refusals the command line gives.  The messages name the options as the caller's user spells them
(OptionNames: the API's keywords by default, the CLI passes its options).

    folder options   resume, restart and overwrite together (check_folder_options); the folder itself, which run
                     it may hold and what a restart may leave in it: io/run_dir.py
    a resumed run    keeps its scene, resolution, parameters and model (check_same_scene_name, check_same_arguments,
                     check_same_model: the CLI checks the options given before it builds the scene, Simulation the
                     scene it is given) and its output times (plan)
    plan             what run(t_end, output_every) will do, checked before its first step: the end time against the
                     time the run starts from, the output interval, the step count (MAX_STEPS) and the count and
                     size of the snapshot files (MAX_OUTPUTS; a warning beyond WARN_OUTPUTS or for outputs closer
                     than the time step), the size from the snapshot's field table (snapshot.bytes_per_particle)
"""
from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass

import numpy as np

from warp_sph.kernels.integrate import TARGET_TOL

from .errors import ConfigError
from .snapshot import bytes_per_particle

MAX_STEPS = 1_000_000_000  # steps one run may take (a mistyped t_end or dt, not a wish)
MAX_OUTPUTS = 100_000  # snapshot files one run may write (a mistyped output interval, not a wish)
WARN_OUTPUTS = 1_000


@dataclass(frozen=True)
class OptionNames:
    """How the messages spell a run's options: the Python API's keywords (the defaults) or the CLI's options."""

    out_dir: str = "out_dir"
    overwrite: str = "overwrite=True"
    resume: str = "resume=True"
    restart: str = "restart="
    t_end: str = "t_end"
    output_every: str = "output_every"
    wall_limit: str = "wall_limit"
    resolution: str = "resolution"
    setting: str = "the scene's"  # how a scene parameter or a Model field is set

    @property
    def folder(self) -> tuple:
        """The names= of io/run_dir.py's folder rules: (folder, overwrite, resume)."""
        return (self.out_dir, self.overwrite, self.resume)


API = OptionNames()


def real_number(name, value) -> float:
    """A real number of any type (int, float, numpy scalar) as a float; bools, strings and the rest are a ConfigError
    naming the parameter."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name} must be a number, got {value!r} ({type(value).__name__})")
    return float(value)


def check_wall_limit(wall_limit, names=API):
    """The wall-clock limit of a run [s]: None, or a number >= 0."""
    if wall_limit is None:
        return None
    wall_limit = real_number(names.wall_limit, wall_limit)
    if not math.isfinite(wall_limit) or wall_limit < 0:
        raise ConfigError(f"{names.wall_limit} must be a number of seconds >= 0, got {wall_limit!r}")
    return wall_limit


# ---------------------------------------------------------------------------------------------- the folder
def check_folder_options(out_dir, resume, restart, overwrite, names=API):
    """resume continues the run in out_dir: it needs out_dir and excludes restart and overwrite."""
    if not resume:
        return
    if out_dir is None:
        raise ConfigError(f"{names.resume} continues the run in {names.out_dir}: give {names.out_dir}")
    if restart is not None:
        raise ConfigError(f"{names.resume} continues the run in {names.out_dir} from its latest snapshot or "
                          f"checkpoint; it excludes {names.restart} (which starts from a given snapshot)")
    if overwrite:
        raise ConfigError(f"{names.resume} and {names.overwrite} exclude each other (continue the run in "
                          f"{names.out_dir}, or replace it)")


# ---------------------------------------------------------------------------------------------- a resumed run
def _json(value):
    return json.loads(json.dumps(value, default=str))  # tuples as lists, as they come back from a file


def check_same_scene_name(where, recorded, name):
    if recorded != name:
        raise ConfigError(f"{where}: the run is of scene {recorded!r}, not {name!r}")


def check_same_arguments(where, recorded, given, names=API, partial=False):
    """The resolution and scene parameters of `given` against those `recorded` for the run (scene arguments as
    warp_sph.scenes.load_arguments makes them): a restart or resume continues the run's particles, built with them.
    partial: `given` holds only what a user gave (resolution None where not given)."""
    res = given.get("resolution")
    if (res is not None or not partial) and res != recorded.get("resolution"):
        raise ConfigError(f"{where}: the run has resolution {recorded.get('resolution')!r}; {names.resolution} "
                          f"{res!r} would change it")
    old, new = recorded.get("parameters", {}), given.get("parameters", {})
    for k in sorted(new) if partial else sorted(set(old) | set(new)):
        if _json(new.get(k)) != old.get(k):
            raise ConfigError(f"{where}: the run has scene parameter {k}={old.get(k)!r}; {names.setting} "
                              f"{k}={new.get(k)!r} would change it (the run's particles are built with its "
                              "parameters)")


def check_same_model(where, recorded, model, names=API, partial=False):
    """The Model fields of `model` against those `recorded` for the run: a resumed run keeps its model.  partial:
    `model` holds only the fields a user gave."""
    for k in sorted(model) if partial else sorted(set(recorded) | set(model)):
        if _json(model.get(k)) != recorded.get(k):
            raise ConfigError(f"{where}: the run has Model field {k}={recorded.get(k)!r}; {names.setting} "
                              f"{k}={model.get(k)!r} would change the model of a resumed run (start a new run, or "
                              "restart from a snapshot, to change it)")


# ---------------------------------------------------------------------------------------------- the plan
@dataclass(frozen=True)
class RunStart:
    """What the plan needs to know of the run it continues (Simulation.run_start)."""

    time: float  # [s] where the run starts
    dt_last_nonzero: float  # the last step [s]: the tolerance of an output time (reached)
    resumed: bool
    restarted: bool
    recorded_every: float | None  # the output interval of the run a resume continues
    out_dir: str | None
    dt_estimate: tuple  # (dt [s], the limit that sets it) before the run (resolve.py)
    particles: int
    dim: int
    open_boundaries: bool
    writes_files: bool  # snapshot files (an out_dir; under MPI rank 0's)


@dataclass(frozen=True)
class RunPlan:
    """What run(t_end, output_every) does: to t_end with outputs every `every` seconds, about `steps` steps of dt
    (`dt_limit` sets it) and `outputs` snapshots; finished: a resumed run that has reached t_end (nothing to do);
    warning: what the output interval costs, where it is worth saying."""

    t_end: float
    every: float
    finished: bool = False
    steps: int = 0
    dt: float = 0.0
    dt_limit: str = ""
    outputs: int | float = 0
    warning: str | None = None


def reached(t_end, time, dt_last_nonzero) -> bool:
    """Whether time [s] has reached t_end (to the tolerance of an output time)."""
    return t_end - time <= max(TARGET_TOL * dt_last_nonzero, 1e-12 * abs(t_end))


def plan(t_end, output_every, start: RunStart, names=API) -> RunPlan:
    """The RunPlan of run(t_end, output_every) from `start`, or a ConfigError naming what it refuses: an end time
    before the time a resumed run has reached, or not after the time the run starts from; an output interval that
    is not a positive number or that differs from a resumed run's; a step count beyond MAX_STEPS; more than
    MAX_OUTPUTS snapshot files.  output_every None: the resumed run's interval, else one output at t_end."""
    t_end = real_number(names.t_end, t_end)
    if output_every is not None:
        output_every = real_number(names.output_every, output_every)
        if not math.isfinite(output_every) or output_every <= 0:
            raise ConfigError(f"{names.output_every} must be a positive number, got {output_every!r}")
    time = start.time
    if start.resumed and time - t_end > 1e-6 * abs(time):
        raise ConfigError(f"{names.t_end} {t_end:g} s is before the time the run in {start.out_dir} has reached "
                          f"(t={time:.6g} s): a larger {names.t_end} continues it")
    kept = start.recorded_every if start.resumed else None
    if output_every is not None and kept is not None and abs(output_every - float(kept)) > 1e-12 * float(kept):
        raise ConfigError(f"{names.output_every} {output_every:g} s differs from the output interval of the run in "
                          f"{start.out_dir}, {float(kept):g} s: a resumed run keeps its output times, those of the "
                          "uninterrupted run (start a new run, or restart from a snapshot, to change them)")
    done = math.isfinite(t_end) and reached(t_end, time, start.dt_last_nonzero)
    if start.resumed and done:
        return RunPlan(t_end, output_every or float(kept or 0.0), finished=True)
    if not math.isfinite(t_end) or t_end <= time or (start.restarted and done):
        raise ConfigError(f"{names.t_end} must be a number greater than the time the run starts from "
                          f"({time:.6g} s), got {t_end!r}")
    every = output_every if output_every is not None else float(kept) if kept is not None else t_end - time
    dt, what = start.dt_estimate
    steps = check_step_count(t_end - time, dt, what, names)
    outputs, warning = 0, None
    if start.writes_files:
        outputs, warning = check_output_count(t_end - time, every, dt, start, names)
    return RunPlan(t_end, every, steps=steps, dt=dt, dt_limit=what, outputs=outputs, warning=warning)


def check_step_count(span, dt, what, names=API) -> int:
    """The estimated step count of `span` seconds at dt; refused beyond MAX_STEPS (naming the end time and dt)."""
    n = span / dt if dt > 0 else math.inf
    if not n <= MAX_STEPS:
        raise ConfigError(f"the run would take ~{n:.3g} steps ({span:.6g} s at dt ~ {dt:.3g} s, {what}); the limit "
                          f"is {MAX_STEPS:,} steps: choose a smaller {names.t_end} (or a larger dt)")
    return int(math.ceil(n))


def check_output_count(span, every, dt, start: RunStart, names=API):
    """(count, warning) of the snapshot files of `span` seconds at one every `every` seconds: refused beyond
    MAX_OUTPUTS files; a warning (None if there is nothing to say) beyond WARN_OUTPUTS or where outputs come closer
    than the time step (each then forces a step of its own), with the count and the size."""
    n_out = span / every + 1
    if n_out <= MAX_OUTPUTS + 1:
        n_out = int(math.ceil(span / every - 1e-9)) + 1
    per = start.particles * bytes_per_particle(start.dim, start.open_boundaries)
    count = f"{n_out:,}" if isinstance(n_out, int) else f"~{n_out:.3g}"
    size = f"{count} snapshot files of ~{per / 1e6:.3g} MB ({n_out * per / 1e9:.3g} GB in all)"
    if n_out > MAX_OUTPUTS:
        raise ConfigError(f"{names.output_every} {every:g} s would write {size}; the limit is {MAX_OUTPUTS:,} files: "
                          f"choose a larger {names.output_every}")
    close = every < dt
    if not (n_out > WARN_OUTPUTS or close):
        return n_out, None
    why = f", closer than the time step (~{dt:.3g} s): each output forces a step of its own" if close else ""
    return n_out, f"{names.output_every} {every:g} s writes {size}{why}"
