"""Hydrostatic tank (docs/validation.md#hydrostatic) at H/dx = 40 to t sqrt(g/H) = 100 for several PST variants: which
term drives the slow drift measured with the PST on.   python benchmarks/studies/hydro_variants.py --device cuda
[--json out.json]

Two variants measured with it on 2026-12-13 (docs/model.md#shifting, #shifting-terms) were removed from the model
since: the local PST spacing and the difference form of C2/M2 (docs/model.md#removed)."""
import argparse
import json

from warp_sph import validation as V

VARIANTS = {
    "defaults": {},
    "no_C2_M2": {"shifting_terms": False},
    "no_M3": {"shifting_m3": False},
    "pst_off": {"shifting": "none"},
}

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cuda")
ap.add_argument("--json", default=None)
ap.add_argument("--resolution", type=int, default=40)
ap.add_argument("variants", nargs="*")
a = ap.parse_args()
out = {}
for name in a.variants or VARIANTS:
    r = V.hydrostatic(a.device, model=VARIANTS[name], resolution=a.resolution)
    m = r["metrics"]
    out[name] = {"passed": r["passed"], "p_bottom": m["bottom_pressure_ratio"], "drift_dx": m["surface_drift_dx"],
                 "ek_max": m["ek_ratio_max"], "penetrations": m["penetrations"], "steps": r.get("steps"),
                 "wall_s": r["wall_seconds"], "ek_series": m["ek_series"]}
    o = out[name]
    print(f"{name:<20} {'PASS' if o['passed'] else 'FAIL'} p_bottom {o['p_bottom']:.4f} drift {o['drift_dx']:.3f} dx "
          f"E_k {o['ek_max']:.2e} pen {o['penetrations']} ({o['wall_s']:.0f} s)", flush=True)
    if a.json:
        json.dump(out, open(a.json, "w"), indent=1)
