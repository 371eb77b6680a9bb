"""The FTLE over a run's snapshots (``warp-sph post RUN_DIR --ftle T``): pairs each chosen snapshot at t0 with the
one nearest t0 + T and adds the per-particle FTLE to it (warp_sph/post/flow_map.py).

For each chosen snapshot at t0 the snapshot nearest t0 + T (within half an output interval) gives the flow map; the
snapshot at t0 gets the dataset `ftle` [1/s] (T > 0) or `ftle_backward` (T < 0), NaN where undefined, and the
attribute `ftle_window` / `ftle_backward_window` = the actual t1 - t0 [s]; rewritten atomically (write_snapshot).
Snapshots without a partner (the last ones of a run for T > 0) are left as they are.  Drawing the FTLE (its
iso-surface as USD) is the renderer's: render/ftle_surfaces.py passes it in as on_frame."""
from __future__ import annotations

import json
import math

import h5py
import numpy as np

from warp_sph.errors import ConfigError
from warp_sph.io.hdf5 import read_snapshot, write_snapshot
from warp_sph.io.run_dir import snapshot_paths

from .flow_map import ftle_between


def dataset_name(window: float) -> str:
    return "ftle" if window > 0 else "ftle_backward"


def snapshot_times(paths) -> np.ndarray:
    out = []
    for _, p in paths:
        try:
            with h5py.File(p, "r") as f:
                out.append(float(f.attrs["time"]))
        except (OSError, KeyError) as e:
            raise ConfigError(f"cannot read the time of snapshot {p}: {e}") from None
    return np.asarray(out)


def partner_index(times: np.ndarray, k: int, window: float):
    """Index of the snapshot nearest times[k] + window, or None if none lies within half the median output
    interval of it (or it is snapshot k itself)."""
    if len(times) < 2:
        return None
    target = times[k] + window
    j = int(np.argmin(np.abs(times - target)))
    half = 0.5 * float(np.median(np.abs(np.diff(times))))
    if j == k or abs(times[j] - target) > half + 1e-12 * max(1.0, abs(target)):
        return None
    return j


def check_ftle_args(window, iso):
    if window is None:
        if iso is not None:
            raise ConfigError("--ftle-iso needs --ftle T (the FTLE window)")
        return
    if not isinstance(window, (int, float)) or isinstance(window, bool) or not math.isfinite(window) or window == 0:
        raise ConfigError(f"--ftle T must be a non-zero number of seconds, got {window!r}")
    if iso is not None and (isinstance(iso, bool) or not isinstance(iso, (int, float)) or not math.isfinite(iso)):
        raise ConfigError(f"--ftle-iso must be a finite number [1/s], got {iso!r}")


def add_ftle(run_dir: str, window: float, paths, device="cpu", on_frame=None, quiet=True) -> dict:
    """Add the FTLE over `window` [s] (< 0: backward) to the snapshots `paths` [(k, path)] of run_dir;
    on_frame(k, snap0, sigma), if given, is called for each snapshot that got one (after it is written)."""
    everything = snapshot_paths(run_dir)
    times = snapshot_times(everything)
    where = {p: i for i, (_, p) in enumerate(everything)}
    name = dataset_name(window)
    done, skipped, sig_max = [], [], -math.inf
    for k, path in paths:
        i = where[path]
        j = partner_index(times, i, window)
        if j is None:
            skipped.append(k)
            continue
        snap0, snap1 = read_snapshot(path), read_snapshot(everything[j][1])
        sig = ftle_between(snap0, snap1, device=device)
        snap0[name] = sig
        snap0[f"{name}_window"] = float(times[j] - times[i])
        write_snapshot(path, snap0, json.dumps(snap0["model"]))
        if np.isfinite(sig).any():
            sig_max = max(sig_max, float(np.nanmax(sig)))
        done.append(k)
        if on_frame is not None:
            on_frame(k, snap0, sig)
        if not quiet:
            print(f"[warp-sph post] {name} of snapshot {k} over {times[j] - times[i]:+.4g} s: max "
                  f"{np.nanmax(sig) if np.isfinite(sig).any() else float('nan'):.4g} 1/s", flush=True)
    return {"ftle_dataset": name, "ftle_window": float(window), "ftle_frames": done, "ftle_skipped": skipped,
            "ftle_max": sig_max if math.isfinite(sig_max) else None}
