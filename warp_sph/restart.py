"""Restart and resume: what a run continues from — the snapshot's particles, time, step, numbering and recorded run
settings — checked against the scene built anew (which supplies the metrics and the open-boundary geometry), and the
summary of the run it continues.  Simulation calls load_restart() once, before it builds its Solver."""
from __future__ import annotations

import dataclasses
import json
import os
import re
from dataclasses import dataclass, field

import numpy as np

from warp_sph.kernels.enums import Kind

from .errors import ConfigError
from .io.hdf5 import read_restart
from .io.run_dir import snapshot_files as run_snapshot_files
from .model import Model
from .run_rules import API, check_same_arguments, check_same_model, check_same_scene_name
from .snapshot import particleset_from_snapshot

OB_TOTALS = ("mass_in_total", "mass_out_total", "mass_back_total", "mass_deleted_total")
OB_PHASE_TOTALS = ("mass_in_by_phase", "mass_out_by_phase", "mass_back_by_phase", "mass_deleted_by_phase")
RECORDED = ("t_end", "output_every", "dt_last", "dt_last_nonzero", "next_id")


@dataclass
class RestartPoint:
    """What a restart continues from.  pset: the particles (with the built scene's wall mirrors); t0, step0;
    snapshot_base: K of its first snapshot_K.h5; recorded: the run settings of the restart file (RECORDED);
    ob_totals: the open-boundary mass sums so far; scene_arguments: those of the scene, changed by restart_model."""

    pset: object
    t0: float = 0.0
    step0: int = 0
    snapshot_base: int = 0
    recorded: dict = field(default_factory=dict)
    ob_totals: dict = field(default_factory=lambda: {k: 0.0 for k in OB_TOTALS})
    scene_arguments: dict | None = None


def load_restart(restart, built, scene, scene_arguments, resume, restart_model, out_dir, names=API) -> RestartPoint:
    """The RestartPoint of `restart` (a snapshot file), or of a new run (the built ParticleSet) where it is None.
    names: how the messages spell the options (run_rules.OptionNames)."""
    if restart is None:
        if restart_model:
            raise ConfigError("restart_model changes the model stored in a restart snapshot; it needs restart=SNAP.h5 "
                              "(set a new run's model in its scene instead)")
        return RestartPoint(built, scene_arguments=scene_arguments)
    snap = read_restart(restart)  # a corrupt file (checksums, non-finite values) is refused, naming it
    pset = particleset_from_snapshot(snap, restart)
    if scene is not None:  # the scene supplies metrics and open-boundary geometry: it must be the same
        _check_same_scene(restart, snap, pset, built, scene_arguments, bool(resume), names)
    pset.wall_mirror = _wall_mirror(pset, built)
    if restart_model:
        pset.model = _changed_model(pset.model, restart_model)
        if scene_arguments is not None:
            scene_arguments["model"] = dict(scene_arguments["model"], **json.loads(
                json.dumps(restart_model, default=str)))
    try:
        t0, step0 = float(snap["time"]), int(snap["step"])
    except (KeyError, TypeError, ValueError):
        raise ConfigError(f"snapshot {restart} has no valid time/step attributes") from None
    # continue the numbering of the run the snapshot came from, so that restarting into the same out_dir does not
    # overwrite its snapshot_00000.h5, ...
    base = 0
    if "output_index" in snap:
        base = int(snap["output_index"]) + 1
    elif out_dir is not None and os.path.isdir(out_dir):
        idx = [k for k, _ in run_snapshot_files(out_dir)]
        base = max(idx) + 1 if idx else 0
    return RestartPoint(pset, t0, step0, base, {k: snap[k] for k in RECORDED if k in snap},
                        {**{k: float(snap.get(k, 0.0)) for k in OB_TOTALS},
                         **{k: [float(v) for v in np.atleast_1d(snap[k])] for k in OB_PHASE_TOTALS if k in snap}},
                        scene_arguments)


def _changed_model(model, changes):
    """The snapshot's Model with some fields changed (validated like any Model)."""
    Model.check_changes(changes, "restart_model")
    return dataclasses.replace(model, **changes)


def _check_same_scene(path, snap, pset, built, scene_args, compare_model, names):
    """A restart (or resume) continues the particles of `path` in a scene built anew, which supplies the metrics and
    the open-boundary geometry: a ConfigError naming what differs between the two (scene, dx, the scene arguments
    recorded in the snapshot and, for a resume, which must go on as the same run, the model and wall count).  The
    comparisons of the arguments and the model are run_rules' (the CLI's checks of a resume's options are too)."""
    where = f"{'resume' if compare_model else 'restart'} {path}"
    check_same_scene_name(where, pset.name, built.name)
    if abs(pset.dx - built.dx) > 1e-9 * built.dx:
        raise ConfigError(
            f"{where}: the snapshot has dx={pset.dx:.6g} m but scene {built.name!r} has "
            f"dx={built.dx:.6g} m; build the scene at the resolution of the original run (its metrics "
            "and geometry depend on it)")
    recorded = json.loads(snap["scene_arguments"]) if "scene_arguments" in snap else None
    if recorded is not None and scene_args is not None:
        check_same_arguments(where, recorded, scene_args, names)
    if compare_model:
        check_same_model(where, json.loads(json.dumps(snap["model"])), built.model.to_dict(), names)
        if pset.dim != built.dim or int(snap.get("n_wall", built.n_wall)) != built.n_wall:
            raise ConfigError(f"{where}: the run has {int(snap.get('n_wall', -1))} wall particles in "
                              f"{pset.dim}D, the scene now {built.n_wall} in {built.dim}D: not the same geometry")


def _wall_mirror(pset, built):
    """Wall mirror vectors of the restarted particles, taken by particle id from the scene as built (snapshots do
    not store them; walls keep their ids for the whole run).  Zero where no wall of the built scene has the id."""
    out = np.zeros((pset.n, 3), np.float32)
    if built.wall_mirror is None or pset.id is None:
        return out
    ids = np.asarray(pset.id, np.int64)
    ok = (ids >= 0) & (ids < built.n)
    ok[ok] &= (built.kind[ids[ok]] == pset.kind[ok]) & (pset.kind[ok] != Kind.FLUID)
    out[ok] = built.wall_mirror[ids[ok]]
    return out


def previous_summary(out_dir, restart, t0, snapshot_base):
    """The summary.json of the run a restart or resume in the same folder continues, cut at the restart time t0
    (metrics) and snapshot index (snapshots); None for a new run or a restart from a file of another folder."""
    if out_dir is None or restart is None:
        return None
    if os.path.dirname(os.path.abspath(restart)) != os.path.abspath(out_dir):
        return None
    path = os.path.join(out_dir, "summary.json")
    try:
        with open(path) as f:
            prev = json.load(f)
    except (OSError, ValueError):
        return None
    if not isinstance(prev, dict):
        return None
    tol = 1e-9 * max(abs(t0), 1e-30)
    pieces = prev.get("pieces")
    if not isinstance(pieces, list):  # a summary written before pieces were recorded: the one run it covers
        pieces = [{"t_start": 0.0, "t": prev.get("simulated_time"), "steps": prev.get("steps_this_run"),
                   "wall_seconds": prev.get("wall_seconds"), "status": prev.get("status")}]
    snaps = [f for f in prev.get("snapshots", []) if (m := re.fullmatch(r"snapshot_(\d+)\.h5", str(f)))
             and int(m.group(1)) < snapshot_base]
    return {"pieces": pieces, "snapshots": snaps,
            "metrics": [m for m in prev.get("metrics", []) if isinstance(m, dict) and m.get("time", 0.0) <= t0 + tol]}
