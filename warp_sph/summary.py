"""summary.json: what a run reports of itself (status, particles, steps, times, model, metrics, snapshots, the pieces
of a run continued by restarts or resumes).  run_summary(sim) reads a Simulation's public state; write_summary_json
writes it atomically."""
from __future__ import annotations

import dataclasses
import os

from .errors import ConfigError
from .io.hdf5 import atomic_write_json


def run_summary(sim) -> dict:
    """The summary dict of `sim` (a Simulation) as it stands."""
    ps = sim.pset
    dev = sim.device
    rate = sim.n_fluid * sim.steps_run / max(sim.wall_seconds, 1e-9)
    out = {
        "status": sim.status,
        "message": sim.status_message,
        "scene": ps.name,
        "device": dev.alias,
        "device_name": dev.name,
        "dim": ps.dim,
        "dx": ps.dx,
        "h": ps.h,
        "particles": {"total": sim.solver.n, "fluid": sim.n_fluid, "wall": ps.n_wall,
                      "capacity": sim.solver.capacity},
        "steps": sim.step_count,
        "steps_this_run": sim.steps_run,
        "simulated_time": sim.time,
        "t_end": sim.t_end,
        "output_every": sim.output_every,
        "wall_seconds": sim.wall_seconds,
        "wall_seconds_this_run": sim.wall_seconds,
        "particle_steps_per_second": rate,
        "model": sim.model.to_dict(),
        "performance": dataclasses.asdict(sim.performance),
        "scene_info": (sim.scene.info if sim.scene is not None else {}),
        "metrics": sim.metrics_history,
        "snapshots": [os.path.basename(p) for p in sim.snapshot_files],
    }
    t0, step0 = sim.start
    piece = {"t_start": t0, "t": sim.time, "steps_start": step0, "steps": sim.steps_run,
             "wall_seconds": sim.wall_seconds, "status": sim.status, "notes": list(sim.notes),
             "from": os.path.basename(sim.restarted_from) if sim.restarted_from else None}
    prev = sim.previous_summary
    if prev is not None:  # a piece of a longer run: the summary covers all of it
        out["pieces"] = prev["pieces"] + [piece]
        out["wall_seconds"] = float(sum(p.get("wall_seconds") or 0.0 for p in out["pieces"]))
        out["metrics"] = prev["metrics"] + sim.metrics_history
        out["snapshots"] = prev["snapshots"] + out["snapshots"]
    else:
        out["pieces"] = [piece]
    if sim.checkpoint_path is not None and sim.status == "wall_limit":
        out["checkpoint"] = os.path.basename(sim.checkpoint_path)
    if sim.solver.open:
        out["open_boundaries"] = {"boundaries": [ob.to_dict() for ob in ps.open_boundaries], **sim.ob_totals}
    if sim.last_good_path is not None:
        out["last_good_snapshot"] = os.path.basename(sim.last_good_path)
    return out


def write_summary_json(s: dict, path, out_dir, status=None, message=None):
    """Write summary `s` as JSON to path (default out_dir/summary.json); status/message override the recorded ones."""
    if path is None:
        if out_dir is None:
            raise ConfigError("write_summary needs a path when the Simulation has no out_dir")
        path = os.path.join(out_dir, "summary.json")
    if status is not None:
        s["status"] = status
    if message is not None:
        s["message"] = message
    atomic_write_json(path, s)
    return path
