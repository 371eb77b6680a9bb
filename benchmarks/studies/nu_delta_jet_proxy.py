"""The time step through a jet impact for each reading of nu^delta (a CPU-sized davinci_jet proxy; the readings and
their results: docs/decisions/001-nu-delta-cap.md).

Every --every steps prints t, dt, the binding limit (kernels/integrate.py compute_dt), max ||D|| and max nu^delta.

    python benchmarks/studies/nu_delta_jet_proxy.py --device cpu --resolution 5 --t-end 0.45 [--set delta_cap=0.1 ...] [--json f]
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

import warp_sph as ws
from warp_sph import Kind, scenes
from warp_sph.model import model_settings
from warp_sph.solver import make_params


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--resolution", type=int, default=5)
    ap.add_argument("--pool-length", type=float, default=3.0)
    ap.add_argument("--pool-width", type=float, default=2.5)
    ap.add_argument("--t-end", type=float, default=0.45)
    ap.add_argument("--max-steps", type=int, default=3000)
    ap.add_argument("--every", type=int, default=20)
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    over = model_settings(a.set)
    scene = scenes.load("davinci_jet", resolution=a.resolution, pool_length=a.pool_length,
                           pool_width=a.pool_width, model=over)
    sim = ws.Simulation(scene, device=a.device, quiet=True, check_every=a.every)
    prm = make_params(sim.pset)
    rows = []
    wall0 = time.perf_counter()
    print(f"# {sim.pset.n} particles, overrides {over}, nu_delta_coef {prm.nu_delta_coef:.4g} m^2, "
          f"nu_delta_max {prm.nu_delta_max:.4g} m^2/s, h {prm.h:.4g} m, c0 {prm.c0:.4g} m/s", flush=True)
    print(f"{'step':>6} {'t':>8} {'dt':>9} {'binds':>9} " + " ".join(f"{n[:9]:>9}" for n in sim.dt_limits())
          + f" {'max|D|':>8} {'max nu_d':>9} {'nfluid':>7}", flush=True)
    blew = None
    while sim.time < a.t_end and sim.step_count < a.max_steps:
        t_prev, s_prev = sim.time, sim.step_count
        try:
            sim.advance(a.every)
        except ws.SimulationBlowUp as e:
            blew = str(e).splitlines()[0]
            break
        limits = sim.dt_limits()  # {name: limit [s]}
        snap = sim.snapshot()
        nd = np.asarray(snap["norm_D"])[np.asarray(snap["kind"]) == Kind.FLUID]
        nd_max = float(nd.max()) if nd.size else 0.0
        nu_max = min(prm.nu_delta_coef * nd_max, prm.nu_delta_max)
        dt_mean = (sim.time - t_prev) / max(sim.step_count - s_prev, 1)
        row = {"step": sim.step_count, "t": sim.time, "dt_mean": dt_mean,
               "limits": limits, "binds": min(limits, key=limits.get),
               "max_norm_D": nd_max, "max_nu_delta": nu_max, "n_fluid": int(sim.n_fluid)}
        rows.append(row)
        print(f"{row['step']:6d} {row['t']:8.4f} {dt_mean:9.3e} {row['binds']:>9} "
              + " ".join(f"{v:9.3e}" for v in limits.values()) + f" {nd_max:8.2f} {nu_max:9.3e} {row['n_fluid']:7d}", flush=True)
    wall = time.perf_counter() - wall0
    out = {"overrides": over, "resolution": a.resolution, "particles": int(sim.pset.n), "t_reached": sim.time,
           "steps": sim.step_count, "wall_s": wall, "blow_up": blew, "rows": rows}
    print(f"# t {sim.time:.4f} s in {sim.step_count} steps, {wall:.0f} s wall, blow-up: {blew}", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
