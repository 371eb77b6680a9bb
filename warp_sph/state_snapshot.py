"""The snapshot of a Solver's current state: the per-particle fields of warp_sph/snapshot.py's FIELDS table, taken
from the Solver's arrays (`source`) or derived (positions, density, the vortex diagnostics of post/diagnostics.py),
plus the run's scalars.  What Simulation.snapshot returns and every output sink is given."""
from __future__ import annotations

import json

import numpy as np
import warp as wp

from warp_sph.kernels.enums import Kind

from .post.diagnostics import snapshot_diagnostics
from .snapshot import FIELDS


def state_snapshot(solver, device, pset, order, time, step, n_fluid, phases, ob_totals) -> dict:
    """The snapshot dict of `solver` (of the run of ParticleSet `pset`, at `time` and `step`, with `n_fluid` fluid
    particles): particles in id order (order "id": fluid first, then walls, as in the HDF5 files) or in the
    solver's own order ("solver"); phases: the (rho0, ...) of each phase (resolve.py); ob_totals: the open
    boundaries' mass sums (written where the solver has open boundaries)."""
    with wp.ScopedDevice(device):
        solver.refresh()
    st, sc, ps = solver.state, solver.scratch, pset
    dim, n = ps.dim, st.n
    if order == "id":
        idx = np.argsort(st.id.numpy()[:n], kind="stable")  # back to the ParticleSet's (id) order
        get = lambda a: a.numpy()[:n][idx]  # noqa: E731
    else:
        idx = slice(None)
        get = lambda a: a.numpy()[:n].copy()  # noqa: E731  (on the CPU a.numpy() is the device memory itself)
    snap = {"time": time, "step": step, "dim": dim, "dx": ps.dx, "h": ps.h, "scene": ps.name,
            "domain_lo": ps.domain_lo, "domain_hi": ps.domain_hi, "period": ps.period, "gravity": ps.gravity,
            "n_fluid": n_fluid, "n_wall": ps.n_wall}
    x = get(st.x)
    fluid = get(st.kind) == Kind.FLUID
    with wp.ScopedDevice(device):
        derived = snapshot_diagnostics(solver, idx)  # Q, vorticity, velocity gradient (kernels/diagnostics.py)
    derived["x"], derived["x_full"] = x[:, :dim].copy(), x
    rho0 = np.array([c[0] for c in phases])
    for spec in FIELDS:
        if spec.written_by == "post" or (spec.written_by == "open" and not solver.open):
            continue
        if spec.source == "derived":
            a = derived[spec.name] if spec.name != "rho" else None
        else:
            holder, name = spec.source.split(".")
            a = get(getattr(st if holder == "state" else sc, name))
            if len(spec.shape) > 1 and spec.shape[1] == "dim":
                a = a[:, :dim].copy()
            if spec.fluid_only:  # 0 at wall particles, whose scratch entries the passes never write
                a[~fluid] = 0
        snap[spec.name] = a
    snap["rho"] = rho0[snap["phase"]] + snap["rho_perturbation"].astype(np.float64)
    if solver.open:
        snap["open_boundaries"] = json.dumps([ob.to_dict() for ob in ps.open_boundaries])
        snap.update(ob_totals)
    return snap
