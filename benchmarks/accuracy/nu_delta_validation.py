"""The validation cases that use the delta-LES term, run for one reading of nu^delta (Model overrides; the readings
and their results: docs/decisions/001-nu-delta-cap.md).

    python benchmarks/accuracy/nu_delta_validation.py --device cpu [--quick] [--set delta_cap=0.1 ...] [--json f] [CASE ...]

CASE: hydrostatic, dam_break, rotating_patch, poiseuille, taylor_green_les (Taylor-Green with the delta-LES
defaults; its decay error is reported, the acceptance case runs the classical delta and does not see the reading).
"""
from __future__ import annotations

import argparse
import json
import sys

from warp_sph import validation as V
from warp_sph.model import model_settings

CASES = ("hydrostatic", "dam_break", "rotating_patch", "poiseuille", "taylor_green_les")
KEYS = ("bottom_pressure_ratio", "ek_ratio_max", "surface_drift_dx", "penetrations", "max_outside_band", "max_lag",
        "interior_min_nn_distance", "interior_lambda_min", "Lz_ratio", "steady_centreline_error",
        "transient_max_error", "decay_error", "l1_velocity_error", "lambda_min", "blow_up")


def run(case, device, quick, over):
    if case == "taylor_green_les":
        return V.taylor_green(device, quick, model=over, les=True)
    return getattr(V, case)(device, quick, model=over)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cases", nargs="*")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    over = model_settings(a.set)
    out = []
    for c in a.cases or CASES:
        r = run(c, a.device, a.quick, dict(over))
        m = {k: r["metrics"][k] for k in KEYS if k in r["metrics"]}
        row = {"case": r["case"], "passed": r["passed"], "steps": r.get("steps"), "wall_s": r["wall_seconds"],
               "metrics": m, "checks": r["checks"]}
        out.append(row)
        print(f"[{'PASS' if r['passed'] else 'FAIL'}] {r['case']:<18} steps={r.get('steps')} "
              f"{r['wall_seconds']:.0f} s {over} " + json.dumps(m, default=float), flush=True)
        if a.json:
            with open(a.json, "w") as f:
                json.dump({"overrides": over, "quick": a.quick, "results": out}, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
