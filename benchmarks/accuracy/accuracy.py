"""Speed against accuracy: validation cases over a ladder of resolutions and model variants, the error
against the reference and the wall time measured in the same run; JSON + log-log charts (PNG and SVG) with the
Pareto front marked.

    warp-sph bench accuracy [--device cuda] [--quick | --tiny] [--out benchmarks/results]
    python benchmarks/accuracy/accuracy.py --device cuda

Cases (errors against analytic solutions or published data, warp_sph.validation):
  taylor_green  2D, Re = 100: |max|u| / exact - 1| at t_end (docs/validation.md#taylor-green)
  hydrostatic   tank at rest: |p_bottom / (rho g H) - 1| (mean of the last 10 time units; E_k in the JSON;
                docs/validation.md#hydrostatic)
  dam_break     2D: RMS of the front Z(T) against Martin & Moyce (a = 2.25 in) for 0.85 <= T <= 3
                (docs/validation.md#dam-break)
Variants (each changes one thing against the delta-LES-SPH defaults):
  default       RK4, LES delta-term (eq. 3), Smagorinsky, tensile switch, PST every RK stage, h = 2 dx (R = 4 dx)
  rk2           RK2 at its own largest acoustic Courant number (Model.CFL_ACOUSTIC_MAX["rk2"])
  classical     classical delta-SPH density diffusion, delta = 0.1 (Antuono 2012)
  pst-once      particle shifting computed once per step (first stage) instead of every stage
  support-3dx   h = 1.5 dx (kernel support 3 dx instead of 4 dx)
Wall time is the time-stepping loop alone (Simulation.wall_seconds), after an untimed warm-up run of each
(case, variant) that compiles its kernels.  float64 is not a variant: the kernels are float32 only.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

import warp_sph as ws
from warp_sph import scenes
from warp_sph import validation as V
from warp_sph.io.hdf5 import atomic_write_json
from warp_sph.model import CFL_ACOUSTIC_MAX

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # chart.py beside it, also when imported by path
from chart import loglog_chart, pareto_front  # noqa: E402

from warp_sph.render.figure import require_matplotlib

COMMAND = "warp-sph bench accuracy"  # names the command in the error without matplotlib (the charts need it)

VARIANTS = {
    "default": {},
    "rk2": {"integrator": "rk2", "cfl_acoustic": CFL_ACOUSTIC_MAX["rk2"]},
    "classical": {"density_diffusion": "classical", "delta": 0.1},
    "pst-once": {"shifting_every_stage": False},
    "support-3dx": {"h_factor": 1.5},
}
NOT_AVAILABLE = {"float64": "the Warp kernels are float32 only (no float64 build of the passes)"}

# resolution ladders and run lengths per mode
LADDERS = {
    "full": {"taylor_green": ([32, 48, 64, 96, 128], 1.0), "hydrostatic": ([20, 30, 40, 60], 50.0),
             "dam_break": ([20, 30, 40, 60, 80], None), "rayleigh_taylor": ([40, 60, 100], 0.9)},
    "quick": {"taylor_green": ([12, 16, 24], 0.1), "hydrostatic": ([10, 16, 20], 5.0),
              "dam_break": ([10, 16], None), "rayleigh_taylor": ([20, 30], 0.9)},
    "tiny": {"taylor_green": ([8, 12], 0.02), "hydrostatic": ([6, 8], 0.5), "dam_break": ([8], None), "rayleigh_taylor": ([16], 0.9)},
}
ERROR_NAMES = {
    "taylor_green": "|max|u| / exact - 1| at t_end",
    "hydrostatic": "|p_bottom / (rho g H) - 1|",
    "dam_break": "RMS(Z - Z_MartinMoyce 2.25in), T = 0.85 to 3",
    "rayleigh_taylor": "|sigma / sigma_viscous theory - 1| (linear, a0 = 0.005 L)",
}
# cases whose experimental reference the scheme does not converge to (the dam-break front runs ahead of Martin &
# Moyce, the more so the finer the run): a second chart compares each run with the finest `default` run instead
SELF_CONVERGENCE = {"dam_break": ("Z_band", "RMS(Z - Z of the finest default run), T = 0.85 to 3")}
# a second error against the exact solution, where the first one is signed and may pass through zero (the TG decay
# error does, between resolutions): a chart of it beside the first
SECOND_ERROR = {"taylor_green": ("l1_velocity_error", "l1", "L1 |u - u_exact| / U at t_end")}  # key, file suffix, label
SCENES = {"taylor_green": "taylor_green_2d", "hydrostatic": "hydrostatic_2d", "dam_break": "dam_break_2d"}
# cases whose validation builds its scene with parameters of its own (the kernels depend on them: periodic images)
SCENE_BUILDERS = {"rayleigh_taylor": V.rayleigh_taylor_linear_scene}


def run_point(case, variant, res, length, device):
    model = dict(VARIANTS[variant])
    if case == "taylor_green":
        r = V.taylor_green(device, resolution=res, t_end=length, les=True, model=model)
        err = abs(r["metrics"]["decay_error"])
        extra = {"l1_velocity_error": r["metrics"]["l1_velocity_error"], "lambda_min": r["metrics"]["lambda_min"]}
    elif case == "hydrostatic":
        r = V.hydrostatic(device, resolution=res, t_nondim=length, model=model)
        err = abs(r["metrics"]["bottom_pressure_ratio"] - 1.0)
        extra = {"ek_ratio_max": r["metrics"]["ek_ratio_max"], "surface_drift_dx": r["metrics"]["surface_drift_dx"]}
    elif case == "dam_break":
        r = V.dam_break(device, resolution=res, model=model)
        m = r["metrics"]
        err = m["rms_vs_mm225"]
        extra = {"max_outside_band": m["max_outside_band"], "Z_band": np.interp(m["T_band"], m["T"], m["Z"]).tolist()}
    elif case == "rayleigh_taylor":
        r = V.rayleigh_taylor_linear(device, resolution=res, t_end=length, model=model)
        err = abs(r["metrics"]["sigma"] / r["metrics"]["sigma_theory"] - 1.0)
        extra = {"sigma": r["metrics"]["sigma"], "sigma_theory": r["metrics"]["sigma_theory"]}
    else:
        raise ws.ConfigError(f"unknown accuracy case {case!r}")
    blow = r["metrics"].get("blow_up")
    wall = r["run_wall_seconds"]
    return {"variant": variant, "resolution": res, "error": float(err) if not blow else float("nan"),
            "wall_seconds": wall, "steps": r["steps"], "fluid_particles": r["fluid_particles"],
            "particle_steps_per_second": r["fluid_particles"] * r["steps"] / max(wall, 1e-9),
            "blow_up": blow, "validation_passed": r["passed"], **extra}


def warm_up(case, variant, res, device):
    """Compile the kernels of (case, variant) outside the timed runs: build, two steps and a snapshot."""
    scene_model = dict(VARIANTS[variant])
    if case in SCENE_BUILDERS:
        scene = SCENE_BUILDERS[case](resolution=res, model=scene_model)
    else:
        scene = scenes.load(SCENES[case], resolution=res, model=scene_model)
    sim = ws.Simulation(scene, device=device, quiet=True)
    sim.advance(2)
    sim.snapshot()


def _checked_names(mode, cases, variants):
    cases = list(cases or LADDERS[mode])
    variants = list(variants or VARIANTS)
    for c in cases:
        if c not in LADDERS[mode]:
            raise ws.ConfigError(f"unknown accuracy case {c!r}; available: {list(LADDERS[mode])}")
    for v in variants:
        if v not in VARIANTS:
            raise ws.ConfigError(f"unknown variant {v!r}; available: {list(VARIANTS)}")
    return cases, variants


def run(device="cpu", mode="quick", out_dir="benchmarks/results", cases=None, variants=None, log=print, merge=None):
    """merge (default: when cases or variants are named): add to / replace in an existing results file."""
    if merge is None:
        merge = bool(cases or variants)
    if mode not in LADDERS:
        raise ws.ConfigError(f"mode must be one of {list(LADDERS)}, got {mode!r}")
    cases, variants = _checked_names(mode, cases, variants)
    from warp_sph.device import resolve_device

    dev = resolve_device(device)
    t_start = time.perf_counter()
    path = os.path.join(out_dir, f"accuracy_{mode}_{dev.alias.split(':')[0]}.json")
    out = {"benchmark": "accuracy", "mode": mode, "device": dev.alias, "device_name": dev.name,
           "date": time.strftime("%Y-%m-%d %H:%M"), "variants": {}, "not_available": NOT_AVAILABLE, "cases": {}}
    if merge and os.path.exists(path):  # a run of some cases / variants adds to (replaces in) the earlier file
        old = json.load(open(path))
        if old.get("mode") == mode and old.get("device_name") == dev.name:
            out["cases"], out["variants"] = old.get("cases", {}), old.get("variants", {})
            log(f"[accuracy] adding to {path}")
    out["variants"].update({v: VARIANTS[v] for v in variants})
    os.makedirs(out_dir, exist_ok=True)
    for case in cases:
        ladder, length = LADDERS[mode][case]
        prev = out["cases"].get(case, {}).get("points", [])
        pts = [p for p in prev if p["variant"] not in variants]
        for v in variants:
            warm_up(case, v, ladder[0], device)
            for res in ladder:
                p = run_point(case, v, res, length, device)
                pts.append(p)
                log(f"[accuracy] {case:<13} {v:<12} res {res:>4}: error {p['error']:.3e}  run {p['wall_seconds']:7.2f} s"
                    f"  {p['steps']:>6} steps  {p['particle_steps_per_second']:.3e} p-steps/s"
                    + (f"  BLOW-UP {p['blow_up']}" if p["blow_up"] else ""))
            # written after every variant: a run cut short keeps what it measured
            _store_case(out, case, ladder, length, pts, out_dir, mode, dev.name)
            out["total_seconds"] = time.perf_counter() - t_start
            atomic_write_json(path, _clean(out))
    log(f"[accuracy] wrote {path} ({time.perf_counter() - t_start:.0f} s)")
    return out, path


def _store_case(out, case, ladder, length, pts, out_dir, mode, device_name):
    err = [p["error"] if p["error"] is not None and p["error"] > 0 else float("nan") for p in pts]
    front = pareto_front([(p["wall_seconds"], e) for p, e in zip(pts, err, strict=True)])
    for i, p in enumerate(pts):
        p["pareto"] = i in front
    c = {"error": ERROR_NAMES[case], "ladder": ladder, "length": length, "points": pts,
         "pareto": [[pts[i]["variant"], pts[i]["resolution"]] for i in front]}
    c["charts"] = draw_charts(case, c, VARIANTS, out_dir, mode, device_name)
    out["cases"][case] = c


def draw_charts(case, data, variant_order, out_dir, mode, device_name):
    """Every chart of a case (error vs wall time, and the second ones below); returns the file names."""
    names = [v for v in variant_order if any(p["variant"] == v for p in data["points"])]
    return (write_charts(case, data, names, out_dir, mode, device_name)
            + write_extra_charts(case, data, names, out_dir, mode, device_name))


def write_extra_charts(case, data, variants, out_dir, mode, device_name):
    """The second charts of SELF_CONVERGENCE and SECOND_ERROR cases (file names)."""
    files = []
    if case in SELF_CONVERGENCE:
        files += write_self_convergence(case, data, variants, out_dir, mode, device_name)
    if case in SECOND_ERROR:
        key, suffix, label = SECOND_ERROR[case]
        files += _error_chart(data["points"], [p.get(key) for p in data["points"]], variants, label,
                              os.path.join(out_dir, f"accuracy_{mode}_{case}_{suffix}"),
                              f"{case.replace('_', '-')}: {suffix} error vs wall time ({mode}, {device_name})",
                              "points: resolution\nwall: time stepping only")
    return files


def _error_chart(points, errs, variants, label, base, title, note):
    nan = float("nan")
    pairs = list(zip(points, errs, strict=True))
    series = [{"label": v, "points": [(p["wall_seconds"], nan if e is None else e, p["resolution"])
                                      for p, e in pairs if p["variant"] == v]} for v in variants]
    loglog_chart(series, title, "wall time of the run [s]", label, base + ".png", base + ".svg", note=note,
                 command=COMMAND)
    return [os.path.basename(base + ".png"), os.path.basename(base + ".svg")]


def self_convergence_errors(points, key):
    """RMS difference of each point's curve `key` from that of the finest `default` run (the finest run of any
    variant without one); the reference run itself gets None. Returns (errors, (variant, resolution) of the reference)."""
    have = [p for p in points if p.get(key) is not None]
    if not have:
        return [None] * len(points), None
    pool = [p for p in have if p["variant"] == "default"] or have
    ref = max(pool, key=lambda p: p["resolution"])
    z0 = np.asarray(ref[key], dtype=float)
    errs = [None if (p is ref or p.get(key) is None) else float(np.sqrt(np.mean((np.asarray(p[key]) - z0) ** 2)))
            for p in points]
    return errs, (ref["variant"], ref["resolution"])


def write_self_convergence(case, data, variants, out_dir, mode, device_name):
    key, label = SELF_CONVERGENCE[case]
    errs, ref = self_convergence_errors(data["points"], key)
    if ref is None:
        return []
    for p, e in zip(data["points"], errs, strict=True):
        p["self_convergence_error"] = e
    data["self_convergence"] = {"error": label, "reference": list(ref)}
    return _error_chart(data["points"], errs, variants, label, os.path.join(out_dir, f"accuracy_{mode}_{case}_self"),
                        f"{case.replace('_', '-')}: self-convergence vs wall time ({mode}, {device_name})",
                        f"reference: {ref[0]} at {ref[1]}\npoints: resolution")


def write_charts(case, data, variants, out_dir, mode, device_name):
    return _error_chart(data["points"], [p["error"] for p in data["points"]], variants, data["error"],
                        os.path.join(out_dir, f"accuracy_{mode}_{case}"),
                        f"{case.replace('_', '-')}: error vs wall time ({mode}, {device_name})",
                        "points: resolution\nwall: time stepping only")


def _clean(o):
    """JSON-safe: NaN/inf -> None."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, np.integer):
        return int(o)
    return o


def add_arguments(ap):
    ap.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: cuda if available, else cpu)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="short ladders that run on the CPU in a few minutes")
    g.add_argument("--tiny", action="store_true", help="the smallest ladders (CI smoke test, seconds)")
    ap.add_argument("--out", default="benchmarks/results", metavar="DIR", help="output folder (JSON, PNG, SVG)")
    ap.add_argument("--case", action="append", metavar="CASE", help=f"only these cases ({', '.join(LADDERS['full'])})")
    ap.add_argument("--variant", action="append", metavar="NAME", help=f"only these variants ({', '.join(VARIANTS)})")
    ap.add_argument("--warm-jobs", type=int, default=0, metavar="N",
                    help="first compile every (case, variant) pair's kernels in N parallel processes (they land in "
                         "Warp's kernel cache, so the timed runs load them instead of compiling one after another)")
    ap.add_argument("--warm-only", action="store_true", help=argparse.SUPPRESS)  # one warm-up process of --warm-jobs


def main_args(a):
    device = a.device
    if device is None:
        import warp as wp

        from warp_sph.device import init_warp

        init_warp()
        device = "cuda" if wp.is_cuda_available() else "cpu"
    mode = "tiny" if a.tiny else ("quick" if a.quick else "full")
    if a.warm_jobs < 0:  # add_arguments is the one parser of these options (the CLI's `bench accuracy` uses it too)
        raise ws.ConfigError(f"--warm-jobs must be >= 0, got {a.warm_jobs}")
    cases, variants = _checked_names(mode, a.case, a.variant)
    if a.warm_only:
        for case in cases:
            for v in variants:
                warm_up(case, v, LADDERS[mode][case][0][0], device)
        return 0
    require_matplotlib(COMMAND)  # the charts: refused before anything runs
    if a.warm_jobs > 0:
        warm_parallel(device, mode, cases, variants, a.warm_jobs)
    run(device, mode, a.out, a.case, a.variant)
    return 0


def warm_parallel(device, mode, cases, variants, jobs, log=print):
    """Compile the kernels of every (case, variant) pair in `jobs` parallel processes (Warp's on-disk kernel cache);
    the compile time stays out of the timed runs either way, this only shortens the whole benchmark."""
    import subprocess
    from concurrent.futures import ThreadPoolExecutor

    flag = {"tiny": ["--tiny"], "quick": ["--quick"], "full": []}[mode]
    t0 = time.perf_counter()

    def one(pair):
        cmd = [sys.executable, os.path.abspath(__file__), "--warm-only", "--device", device, "--case", pair[0],
               "--variant", pair[1]] + flag
        return pair, subprocess.run(cmd, capture_output=True, text=True).returncode

    with ThreadPoolExecutor(max_workers=jobs) as ex:
        failed = [p for p, rc in ex.map(one, [(c, v) for c in cases for v in variants]) if rc != 0]
    log(f"[accuracy] kernels compiled in {time.perf_counter() - t0:.0f} s ({jobs} processes)"
        + (f"; warm-up failed for {failed} (compiled again in the run)" if failed else ""))


def replot(path):
    """Redraw the charts of a results JSON (beside it) without running anything."""
    require_matplotlib(COMMAND)
    data = json.load(open(path))
    for case, c in data["cases"].items():
        c["error"] = ERROR_NAMES.get(case, c["error"])
        c["charts"] = draw_charts(case, c, list(data["variants"]), os.path.dirname(os.path.abspath(path)),
                                  data["mode"], data["device_name"])
    atomic_write_json(path, _clean(data))  # the file's chart lists follow what was drawn


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(ap)
    ap.add_argument("--replot", metavar="JSON", help="only redraw the charts of a results file")
    a = ap.parse_args(argv)
    if a.replot:
        replot(a.replot)
        return 0
    return main_args(a)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ws.ConfigError as e:  # e.g. no matplotlib: one line, exit 2
        print(f"accuracy.py: error: {e}", file=sys.stderr)
        sys.exit(2)
