"""A run's output folder: which files belong to a run, the folder rules (a new run refuses a folder holding
another run unless told to overwrite or resume it; a restart writes into its snapshot's own folder or a folder
holding no run, and never leaves two histories in one series) and what a resumed run continues from.

Files of a run (written by warp_sph.Simulation and the CLI):
    snapshot_K.h5 (the output series), snapshots.xdmf, xdmf_connectivity.h5, summary.json,
    checkpoint.h5 (restart file of a run stopped at its wall limit), last_good.h5 (after a blow-up),
    in usd/ and render/ the files made from the snapshots by --usd, `warp-sph post --usd` and `warp-sph render`
    (known by their names: OWN_FILES)
A folder holds a run where it holds a snapshot, summary.json or checkpoint.h5.  The lock (.warp-sph.lock) is
io/run_lock.py's.
"""
from __future__ import annotations

import json
import os
import re
import warnings

from warp_sph.errors import ConfigError

from .atomic import TEMPORARY_RE, remove_stale_temporaries
from .run_lock import LOCK, RunLock  # noqa: F401  (the lock's old home)

SNAPSHOT_RE = re.compile(r"snapshot_(\d+)\.h5")
CHECKPOINT = "checkpoint.h5"
SUMMARY = "summary.json"
LAST_GOOD = "last_good.h5"
RUN_FILES = (SUMMARY, CHECKPOINT, "snapshots.xdmf", "xdmf_connectivity.h5", LAST_GOOD)
RECORDS = (SUMMARY, CHECKPOINT)  # with the snapshots: what makes a folder hold a run
# what warp-sph writes inside usd/ and render/ (paths relative to those folders)
OWN_FILES = {
    "usd": re.compile(r"(run|static)\.usd[ac]|manifest\.usda|frames/frame_\d+\.usd[ac]|ftle(_backward)?_\d+\.usdc"),
    "render": re.compile(r"(iso|air|leonardo)/\1_\d+\.png|slice/slice_(speed|vorticity)_\d+\.png"),
}


def holds_run(out_dir) -> bool:
    """Whether out_dir holds a run: a snapshot, summary.json or checkpoint.h5 (other files, and usd/ or render/
    folders alone, are no run)."""
    return bool(snapshot_files(out_dir)) or any(os.path.isfile(os.path.join(out_dir, f)) for f in RECORDS)


def _own_files_in(out_dir, folder):
    base = os.path.join(out_dir, folder)
    found = []
    for dirpath, _, filenames in os.walk(base):
        for f in filenames:
            rel = os.path.relpath(os.path.join(dirpath, f), base).replace(os.sep, "/")
            if OWN_FILES[folder].fullmatch(rel):
                found.append(f"{folder}/{rel}")
    return found


def run_files(out_dir) -> list:
    """Paths (relative to out_dir) of the files warp-sph wrote there, by name: the run files, the snapshots, the
    temporaries of interrupted writes, and its own files in usd/ and render/ (not a user's files beside them)."""
    if not os.path.isdir(out_dir):
        return []
    top = [f for f in os.listdir(out_dir) if os.path.isfile(os.path.join(out_dir, f))
           and (SNAPSHOT_RE.fullmatch(f) or f in RUN_FILES or TEMPORARY_RE.fullmatch(f))]
    return sorted(top + [p for folder in OWN_FILES for p in _own_files_in(out_dir, folder)])


def snapshot_files(out_dir) -> list:
    """(index K, path) of out_dir/snapshot_K.h5, by K."""
    if not os.path.isdir(out_dir):
        return []
    found = [(int(m.group(1)), f) for f in os.listdir(out_dir) if (m := SNAPSHOT_RE.fullmatch(f))]
    return [(k, os.path.join(out_dir, f)) for k, f in sorted(found)]


def snapshot_paths(run_dir) -> list:
    """snapshot_files of a run folder to post-process: a ConfigError where RUN_DIR is no folder or holds none."""
    if not os.path.isdir(run_dir):
        raise ConfigError(f"RUN_DIR {run_dir}: not a folder")
    found = snapshot_files(run_dir)
    if not found:
        raise ConfigError(f"RUN_DIR {run_dir}: no snapshot_*.h5 files")
    check_one_scene(run_dir, found)
    return found


def check_one_scene(run_dir, found):
    """A ConfigError where the snapshots of RUN_DIR are of more than one scene (files of another run copied in)."""
    scenes = {}
    for _, path in found:
        scenes.setdefault(str((restart_attrs(path) or {}).get("scene")), []).append(os.path.basename(path))
    if len(scenes) > 1:
        main = max(scenes, key=lambda k: len(scenes[k]))
        odd = sorted(f"{', '.join(v[:3])}{' ...' if len(v) > 3 else ''} (scene {k!r})" for k, v in scenes.items()
                     if k != main)
        raise ConfigError(f"RUN_DIR {run_dir}: its snapshots are of {len(scenes)} scenes: {'; '.join(odd)} beside "
                          f"{len(scenes[main])} of scene {main!r}; one folder holds one run: move the others out")


def describe_run(out_dir) -> str:
    """A few words on the run in out_dir, for messages: its scene, snapshot count and time reached."""
    words = []
    try:
        with open(os.path.join(out_dir, SUMMARY)) as f:
            s = json.load(f)
        words.append(f"scene {s.get('scene')!r}, status {s.get('status')!r}, t={float(s.get('simulated_time')):.6g} s")
    except (OSError, ValueError, TypeError, AttributeError):
        pass
    n = len(snapshot_files(out_dir))
    words.append(f"{n} snapshot file(s)")
    if os.path.isfile(os.path.join(out_dir, CHECKPOINT)):
        words.append("a checkpoint")
    return ", ".join(words)


def remove_files(out_dir, files):
    """Delete `files` (paths relative to out_dir), then the sub-folders of usd/ and render/ they leave empty."""
    for f in files:
        os.remove(os.path.join(out_dir, f))
    folders = {os.path.dirname(f) for f in files if os.path.dirname(f)}
    for d in sorted(folders | {d.split("/")[0] for d in folders}, key=len, reverse=True):
        try:
            os.rmdir(os.path.join(out_dir, d))
        except OSError:  # not empty: it holds a user's files
            pass


def clear_run(out_dir):
    """Delete the files warp-sph wrote in out_dir (run_files; not other files a user keeps there)."""
    remove_files(out_dir, run_files(out_dir))


def check_out_dir(out_dir, overwrite=False, names=("out_dir", "overwrite=True", "resume=True")):
    """The folder rule for a new run (neither a resume nor a restart): a folder holding a run is refused, unless
    `overwrite`, which deletes that run's files first.  `names`: how the caller's user spells the folder, the
    overwrite and the resume options (the CLI: --out, --overwrite, --resume; run_rules.OptionNames.folder).  That
    resume and overwrite exclude each other: run_rules.check_folder_options."""
    remove_stale_temporaries(out_dir)
    if not holds_run(out_dir):
        return
    if overwrite:
        clear_run(out_dir)
        return
    raise ConfigError(f"{names[0]} {os.fspath(out_dir)!r} already holds a run ({describe_run(out_dir)}); use "
                      f"{names[1]} to replace it (its files are deleted) or {names[2]} to continue it, or choose "
                      "another folder")


def _same_folder(a, b) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def later_files(out_dir, restart) -> list:
    """The files of out_dir written after the restart file `restart` (of that folder): snapshots numbered after its
    output_index, and a checkpoint or last_good.h5 of a later step.  A restart from it must not leave them beside
    its own series."""
    a = restart_attrs(restart) or {}
    if "output_index" not in a:  # an old file: the restart numbers its snapshots after the last one
        return []
    later = [os.path.basename(p) for k, p in snapshot_files(out_dir) if k > int(a["output_index"])]
    for f in (CHECKPOINT, LAST_GOOD):
        p = os.path.join(out_dir, f)
        if os.path.isfile(p) and not _same_folder(p, restart):
            b = restart_attrs(p)
            if b is None or int(b.get("step", 0)) > int(a.get("step", 0)):
                later.append(f)
    return later


def check_restart_folder(out_dir, restart, overwrite=False, names=("out_dir", "overwrite=True", "resume=True")):
    """The folder rule for a restart: into the restart file's own folder it continues that run, where nothing was
    written after the file (else refused naming what, unless `overwrite`, which deletes it: the series never holds
    two histories); into another folder it is a new run there (check_out_dir)."""
    if not _same_folder(os.path.dirname(os.path.abspath(restart)), out_dir):
        check_out_dir(out_dir, overwrite=overwrite, names=names)
        return
    remove_stale_temporaries(out_dir)
    later = later_files(out_dir, restart)
    if not later:
        return
    if overwrite:
        remove_files(out_dir, later)
        return
    shown = ", ".join(later[:4]) + (f" and {len(later) - 4} more" if len(later) > 4 else "")
    raise ConfigError(f"{names[0]} {os.fspath(out_dir)!r} holds files written after {os.path.basename(restart)} "
                      f"({shown}): a restart from it would leave two histories in one series; use {names[1]} to "
                      "delete them, or restart into another folder")


# ---------------------------------------------------------------------------------------------- resuming
def restart_attrs(path) -> dict | None:
    """The HDF5 attributes of a snapshot or checkpoint (None where the file is not readable as HDF5)."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            return {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    except (OSError, ValueError):
        return None


def restart_problem(path) -> str | None:
    """Why a resume cannot continue from `path` (an empty, truncated or corrupt file: its checksums, non-finite
    values, fluid outside the domain), or None where it can."""
    from .hdf5 import read_restart

    if os.path.getsize(path) == 0:
        return "empty file"
    try:
        read_restart(path)
    except ConfigError as e:
        return str(e).replace(f"{path}: ", "").replace(f" {path}", "")
    return None


def _readable_points(out_dir):
    """(step, tie-break, path) of the checkpoint and the latest usable snapshot, and the files skipped (with why)."""
    points, skipped = [], []
    for _, path in reversed(snapshot_files(out_dir)):
        why = restart_problem(path)
        if why is None:
            points.append((int(restart_attrs(path)["step"]), 0, path))
            break
        skipped.append(f"{os.path.basename(path)} ({why})")
    ck = os.path.join(out_dir, CHECKPOINT)
    if os.path.isfile(ck):
        why = restart_problem(ck)
        if why is None:
            points.append((int(restart_attrs(ck)["step"]), 1, ck))
        else:
            skipped.append(f"{CHECKPOINT} ({why})")
    return points, skipped


def latest_restart_point(out_dir, warn=True):
    """The file a resumed run continues from: checkpoint.h5 or the last usable snapshot, whichever holds the later
    step (the checkpoint on a tie: it is written after the output of its step); None where the folder holds no run.
    Unusable files (restart_problem) are skipped, saying so (a warning, where `warn`); a folder holding a run but
    no usable file is a ConfigError naming them."""
    points, skipped = _readable_points(out_dir)
    if not points:
        if skipped or holds_run(out_dir):
            raise ConfigError(f"cannot resume the run in {os.fspath(out_dir)!r}: no usable snapshot or checkpoint"
                              + (f" ({'; '.join(skipped)})" if skipped else "")
                              + "; start it anew (--overwrite deletes its files) or choose another folder")
        return None
    best = max(points)[2]
    if skipped and warn:
        warnings.warn(f"resume: skipped {'; '.join(skipped)}; continuing from {os.path.basename(best)}",
                      stacklevel=2)
    return best
