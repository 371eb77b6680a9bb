"""Where a run goes wrong: per snapshot, the fastest fluid particles and the density extremes, with positions and
neighbour counts (the numbers a blow-up report leaves out).

    python benchmarks/studies/snapshot_stats.py RUN_DIR [--top 3] [--last N]    # every snapshot_*.h5 and last_good.h5 in RUN_DIR
"""
import argparse
import glob
import os
import sys

import numpy as np

from warp_sph import Kind
from warp_sph.io.hdf5 import read_snapshot


def neighbour_counts(x, pts, radius):
    """Number of particles of x within radius of each of pts (brute force over a few query points)."""
    return [int(np.count_nonzero(np.sum((x - p) ** 2, axis=1) < radius * radius)) - 1 for p in pts]


def stats(snap, top=3):
    dim = int(snap["dim"])
    fl = snap["kind"] == Kind.FLUID
    x, v, ph = snap["x"][fl, :dim], snap["v"][fl, :dim], snap["phase"][fl]
    rho0 = [snap["model"]["rho0"]] + [p["rho0"] for p in snap["model"].get("phases", [])]
    ratio = snap["rho"][fl] / np.asarray(rho0)[ph]
    speed = np.linalg.norm(v, axis=1)
    R = 2.0 * float(snap["h"])
    xa = snap["x"][:, :dim]
    out = {"time": float(snap["time"]), "step": int(snap["step"]), "n_fluid": int(fl.sum())}
    for name, order in (("fastest", np.argsort(-speed)[:top]), ("lowest_rho", np.argsort(ratio)[:top]),
                        ("highest_rho", np.argsort(-ratio)[:top])):
        nb = neighbour_counts(xa, x[order], R)
        out[name] = [{"id": int(snap["id"][fl][i]), "x": np.round(x[i], 3).tolist(), "speed": round(float(speed[i]), 3),
                      "rho_ratio": round(float(ratio[i]), 4), "phase": int(ph[i]), "neighbours": n}
                     for i, n in zip(order, nb, strict=True)]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--top", type=int, default=3)
    ap.add_argument("--last", type=int, default=0, help="only the last N snapshots (default: all)")
    a = ap.parse_args(argv)
    files = sorted(glob.glob(os.path.join(a.run_dir, "snapshot_*.h5")))[-a.last if a.last > 0 else 0:]
    if os.path.exists(os.path.join(a.run_dir, "last_good.h5")):
        files.append(os.path.join(a.run_dir, "last_good.h5"))
    if not files:
        print(f"snapshot_stats: no snapshots in {a.run_dir}", file=sys.stderr)
        return 2
    for f in files:
        s = stats(read_snapshot(f), a.top)
        print(f"{os.path.basename(f)}  t = {s['time']:.4f} s  step {s['step']}  fluid {s['n_fluid']}")
        for name in ("fastest", "lowest_rho", "highest_rho"):
            for p in s[name]:
                print(f"   {name:12s} #{p['id']:<9d} x={p['x']} |u|={p['speed']:.3f} rho/rho0={p['rho_ratio']:.4f} "
                      f"phase {p['phase']} neighbours {p['neighbours']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
