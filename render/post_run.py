"""``warp-sph post RUN_DIR``: post-processing of a run's HDF5 snapshots (after the run, on cpu or cuda).

For every N-th snapshot: the vortex diagnostics (Q, vorticity; recomputed where the snapshot lacks them or on
request), then with usd=True the iso-surfaces and one USD frame (render/usd.py); always the XDMF3 sidecar.
Without usd, snapshots that lack Q / vorticity get them added (rewritten atomically).  With ftle = T [s] the chosen
snapshots also get the FTLE over the window T (warp_sph/post/ftle_run.py, its iso-surfaces render/ftle_surfaces.py; T < 0:
backward).  The command's driver: above io and warp_sph.post, whose physics it calls."""
from __future__ import annotations

import json
import math
import os
import time as _time

import numpy as np
import warp as wp

from warp_sph.device import resolve_device
from warp_sph.errors import ConfigError
from warp_sph.io.hdf5 import read_snapshot, write_snapshot
from warp_sph.io.run_dir import snapshot_paths
from warp_sph.io.xdmf import XdmfWriter
from warp_sph.kernels.enums import Kind
from warp_sph.post.diagnostics import snapshot_diagnostics, solver_for_snapshot
from warp_sph.post.ftle_run import check_ftle_args


class _DiagnosticsEngine:
    """One Solver reused for every snapshot of a run (same particle count): load the state, refresh, diagnose."""

    def __init__(self, device):
        self.device, self.solver = device, None

    def __call__(self, snap):
        if self.solver is None or self.solver.n != len(snap["kind"]):
            self.solver = solver_for_snapshot(snap, self.device)
        else:
            v = np.asarray(snap["v"], np.float32)
            v3 = np.concatenate([v, np.zeros((len(v), 3 - v.shape[1]), np.float32)], axis=1)
            with wp.ScopedDevice(self.solver.device):
                self.solver.state.load(snap["x_full"], v3, snap["rho_perturbation"])
                self.solver.refresh()
        with wp.ScopedDevice(self.solver.device):
            return snapshot_diagnostics(self.solver, np.arange(self.solver.n))


def post_run(run_dir, q_iso=200.0, usd=False, every=1, device="cpu", fmt="usdc", n_trajectories=64,
             recompute=False, grid_spacing=None, quiet=True, ftle=None, ftle_iso=None) -> dict:
    """Post-process RUN_DIR; returns a summary (frames, seconds, USD bytes per particle per frame)."""
    if not isinstance(every, int) or isinstance(every, bool) or every < 1:
        raise ConfigError(f"--every must be a positive integer, got {every!r}")
    check_ftle_args(ftle, ftle_iso)
    resolve_device(device)
    paths = snapshot_paths(run_dir)[::every]
    engine = _DiagnosticsEngine(device)
    writer = None
    if usd:
        from .usd import UsdRunWriter

        times = [float(read_snapshot(paths[i][1])["time"]) for i in (0, -1)]
        span = paths[-1][0] - paths[0][0]
        interval = (times[1] - times[0]) / span if span > 0 and times[1] > times[0] else 1.0
        writer = UsdRunWriter(os.path.join(run_dir, "usd"), interval, fmt=fmt, q_iso=q_iso,
                              n_trajectories=n_trajectories, device=device, grid_spacing=grid_spacing)
    t_diag = 0.0
    q_max = -math.inf  # the largest Q of the fluid over the frames: tells whether q_iso meets the flow at all
    for k, path in paths:
        snap = read_snapshot(path)
        t0 = _time.perf_counter()
        missing = any(k not in snap for k in ("Q", "vorticity", "velocity_gradient"))
        if recompute or missing:
            snap.update(engine(snap))
        t_diag += _time.perf_counter() - t0
        fluid = np.asarray(snap["kind"]) == Kind.FLUID
        if fluid.any():
            q_max = max(q_max, float(np.max(np.asarray(snap["Q"])[fluid])))
        if missing and not usd:
            write_snapshot(path, snap, json.dumps(snap["model"]))
        snap.setdefault("output_index", k)
        if writer is not None:
            writer.write_frame(snap)
            if not quiet:
                s = writer.stats[-1]
                print(f"[warp-sph post] frame {k}: {s['faces_Q']} Q faces, {s['faces_free_surface']} surface faces, "
                      f"{s['bytes'] / 1e6:.3g} MB, {s['surfaces_s'] + s['usd_s']:.3g} s", flush=True)
    ftle_out = {}
    if ftle is not None:
        from .ftle_surfaces import ftle_run

        ftle_out = ftle_run(run_dir, ftle, paths, device=device, iso=ftle_iso, spacing=grid_spacing, quiet=quiet)
    xdmf = XdmfWriter(run_dir).write()
    out = {"snapshots": len(paths), "diagnostics_s_per_frame": t_diag / len(paths), "xdmf": xdmf, "q_iso": q_iso,
           "q_max": q_max if math.isfinite(q_max) else None}
    if writer is not None:
        out.update(writer.summary())
    out.update(ftle_out)
    return out
