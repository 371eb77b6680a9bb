"""HDF5 snapshots, written atomically (temporary file in the same folder, then os.replace).

Schema (format_version 1): one file per output time; its datasets and attributes are the table of
warp_sph/snapshot.py (FIELDS, ATTRS), appended below.  `warp-sph post --ftle T` (render/ftle_surfaces.py) adds ftle or
ftle_backward with the attribute ftle_window / ftle_backward_window.  A run also writes what a restart or resume
continues with (output_every, t_end, dt_last, dt_last_nonzero, next_id, scene_arguments); checkpoint.h5, the restart
file of a run stopped at its wall limit, is a snapshot of this schema too.
"""
from __future__ import annotations

import json
import os

import h5py
import numpy as np

from warp_sph.kernels.enums import Kind

from ..errors import ConfigError, OutputError  # noqa: F401  (OutputError: raised by output_error)
from ..snapshot import ATTR_NAMES, FIELDS, FORMAT_VERSION, check_fields, schema_text
from .atomic import atomic_output, output_error, write_atomic  # noqa: F401

if __doc__:  # None under python -OO
    __doc__ += schema_text()


def snapshot_bytes(snap: dict, model_json: str) -> bytes:
    """The HDF5 file image of a snapshot, built in memory (h5py's core driver, no backing store): the disk is only
    written by write_snapshot, in one piece, so that a full disk is an OSError there, not a crash inside libhdf5."""
    with h5py.File(f"snapshot-{id(snap)}.h5", "w", driver="core", backing_store=False) as f:
        f.attrs["format_version"] = FORMAT_VERSION
        for k in ATTR_NAMES:
            if k in snap:
                f.attrs[k] = snap[k]
        f.attrs["model"] = model_json
        check_fields(snap)
        for spec in FIELDS:
            if spec.name in snap:
                _dataset(f, spec.name, snap[spec.name])
        f.flush()
        return f.id.get_file_image()


def _dataset(f, name, data):
    """A dataset with a Fletcher-32 checksum (read back, a changed byte is an error rather than wrong numbers)."""
    data = np.asarray(data)
    if data.size == 0:  # a filter needs chunks, and an empty dataset has none
        return f.create_dataset(name, data=data)
    return f.create_dataset(name, data=data, fletcher32=True)


def write_snapshot(path, snap: dict, model_json: str):
    """Write a snapshot dict (as returned by Simulation.snapshot) to `path` atomically.  A full disk (or any failed
    write) is an OutputError "no space left writing <file>" naming it (the file is not written, the previous one is
    kept)."""
    data = snapshot_bytes(snap, model_json)
    try:
        write_atomic(path, data)
    except OSError as e:
        raise output_error(e, path, len(data)) from None


def read_snapshot(path) -> dict:
    """Read a snapshot written by write_snapshot; attributes and datasets in one dict."""
    if not os.path.isfile(path):
        raise ConfigError(f"snapshot file not found: {path}")
    try:
        with h5py.File(path, "r") as f:
            out = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
            for k in f.keys():
                out[k] = f[k][()]
    except (OSError, ValueError, KeyError) as e:
        raise ConfigError(f"cannot read snapshot {path}: {e}") from None
    if out.get("format_version") != FORMAT_VERSION or "x_full" not in out:
        raise ConfigError(f"{path} is not a warp-sph snapshot (format_version {FORMAT_VERSION})")
    try:
        out["model"] = json.loads(out["model"])
    except (KeyError, TypeError, ValueError):
        raise ConfigError(f"{path}: the 'model' attribute (JSON of warp_sph.Model) is missing or invalid") from None
    if not isinstance(out["model"], dict):
        raise ConfigError(f"{path}: the 'model' attribute is not a JSON object")
    return out


RESTART_VALUES = ("x_full", "v", "rho_perturbation", "mass")


def check_values(snap: dict, path):
    """A ConfigError naming `path` and the dataset where a restart could not continue from the snapshot's values:
    non-finite positions, velocities, density perturbations or masses, or fluid outside the domain along an axis
    that is not periodic (the run would have stopped as a blow-up before writing it)."""
    for k in RESTART_VALUES:
        if k in snap and not np.all(np.isfinite(np.asarray(snap[k], np.float64))):
            raise ConfigError(f"snapshot {path}: dataset {k} holds non-finite values (a corrupt file)")
    try:
        x, kind, dim = np.asarray(snap["x_full"]), np.asarray(snap["kind"]), int(snap["dim"])
        lo, hi, period = (np.asarray(snap[k], float) for k in ("domain_lo", "domain_hi", "period"))
    except (KeyError, TypeError, ValueError):
        raise ConfigError(f"snapshot {path}: the datasets or attributes a restart reads are missing") from None
    fluid = x[kind == Kind.FLUID]
    for a in range(dim):
        tol = 1e-6 * max(hi[a] - lo[a], 1e-12)
        if period[a] <= 0 and fluid.size and (fluid[:, a].min() < lo[a] - tol or fluid[:, a].max() > hi[a] + tol):
            raise ConfigError(f"snapshot {path}: dataset x_full has fluid outside the domain along {'xyz'[a]} "
                              "(a corrupt file)")


def read_restart(path) -> dict:
    """read_snapshot, then check_values: the snapshot a restart or resume can continue from."""
    snap = read_snapshot(path)
    check_values(snap, path)
    return snap


def atomic_write_json(path, obj):
    text = json.dumps(obj, indent=2, default=_json_default) + "\n"
    try:
        write_atomic(path, text)
    except OSError as e:
        raise output_error(e, path) from None


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    return str(o)
