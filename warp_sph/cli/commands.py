"""The commands beside `run`: list the scenes, validate (warp_sph.validation, imported when asked), post and render
a run's snapshots (warp_sph.render), bench (benchmarks/ of a source checkout)."""
from __future__ import annotations

import importlib
import os
import sys

from warp_sph.errors import ConfigError

from .common import EXIT_CONFIG, EXIT_FAILED, EXIT_OK, PROG, ArgumentParser, default_device, print_usd
from .values import finite, positive, positive_int, scene_parameters, vector


def cmd_list(args) -> int:
    from warp_sph import scenes

    rows = scenes.describe()
    width = max(len(r[0]) for r in rows)
    for name, desc, res, t_end in rows:
        print(f"{name:<{width}}  resolution {res:<4}  t_end {t_end:<8.4g} s  {desc}")
        params = scene_parameters(name)
        if params:
            print(f"{'':<{width}}  parameters: " + ", ".join(f"{k}={v!r}" for k, v in params.items()))
    print(f"\nRun one with `{PROG} run SCENE [--resolution N] [--t-end T] [--set key=value]...`; keys are scene "
          "parameters or warp_sph.Model fields.")
    return EXIT_OK


def cmd_post(args) -> int:
    from warp_sph.render.post_run import post_run

    every = positive("--every", args.every)
    if not isinstance(every, int):
        raise ConfigError(f"--every must be a positive integer, got {args.every!r}")
    device = args.device if args.device is not None else default_device()
    ftle = None if args.ftle is None else finite("--ftle", args.ftle)
    ftle_iso = None if args.ftle_iso is None else finite("--ftle-iso", args.ftle_iso)
    s = post_run(args.run_dir, q_iso=finite("--q", args.q), usd=args.usd, every=every, device=device,
                 fmt=args.usd_format, recompute=args.recompute, quiet=args.quiet, ftle=ftle, ftle_iso=ftle_iso)
    if not args.quiet:
        print(f"{PROG}: post {args.run_dir}: {s['snapshots']} snapshot(s), diagnostics {s['diagnostics_s_per_frame']:.3g} s "
              f"per frame; XDMF {s['xdmf']}")
        print_usd(s)
        if ftle is not None:
            print(f"{PROG}: post: {s['ftle_dataset']} over T = {ftle:g} s added to {len(s['ftle_frames'])} snapshot(s)"
                  + (f", max {s['ftle_max']:.4g} 1/s" if s["ftle_max"] is not None else "")
                  + (f"; {len(s['ftle_skipped'])} without a snapshot at t + T" if s["ftle_skipped"] else "")
                  + (f"; {len(s['ftle_meshes'])} FTLE iso-surface(s) in {args.run_dir}/usd" if s["ftle_meshes"] else ""))
        if args.usd and s.get("q_max") is not None and s["q_max"] < s["q_iso"]:
            print(f"{PROG}: post: no Q = {s['q_iso']:g} 1/s^2 surface in any frame: Q in the fluid reaches at most "
                  f"{s['q_max']:.3g} 1/s^2 at a particle; choose --q well below that (the surface is drawn on the "
                  "kernel-smoothed field; the default suits the davinci_jet)")
    return EXIT_OK


def cmd_render(args) -> int:
    from warp_sph.render.raycast import Camera
    from warp_sph.render.views import RenderOptions, render_run

    camera = None
    if args.eye is not None or args.look_at is not None:
        if args.eye is None or args.look_at is None:
            raise ConfigError("--eye and --look-at must be given together")
        fov = positive("--fov", args.fov) if args.fov is not None else 0.0  # 0: fitted to the scene
        camera = Camera(vector("--eye", args.eye), vector("--look-at", args.look_at),
                        vector("--up", args.up) if args.up else (0.0, 0.0, 1.0), float(fov))
    vrange = vector("--range", args.range, 2) if args.range is not None else None
    views = [v.strip() for item in (args.view or ["all"]) for v in item.split(",") if v.strip()]
    opts = RenderOptions(width=positive_int("--width", args.width), height=positive_int("--height", args.height),
                         samples=positive_int("--samples", args.samples), cmap=args.cmap, style=args.style,
                         q_iso=finite("--q", args.q),
                         device=args.device if args.device is not None else default_device(), camera=camera,
                         shadows=args.shadows, vrange=vrange)
    s = render_run(args.run_dir, views, args.frames, args.out, opts, source=args.source, quiet=args.quiet)
    if not args.quiet:
        per = ", ".join(f"{v} {t:.3g} s" for v, t in s["seconds"].items())
        print(f"{PROG}: render {args.run_dir}: {len(s['files'])} PNG file(s) from {len(s['frames'])} frame(s) "
              f"({s['source']}); per frame: {per}")
    return EXIT_OK


def _fmt(v):
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def cmd_validate(args) -> int:
    from warp_sph.device import resolve_device

    device = args.device if args.device is not None else default_device()
    resolve_device(device)
    try:
        validation = importlib.import_module("warp_sph.validation")  # lazily: it imports every scene
    except ImportError as e:
        raise ConfigError(
            f"the validation suite is not available (cannot import warp_sph.validation: {e})") from None
    results = validation.run_cases(args.cases or None, device=device, quick=args.quick)
    if not results:
        print(f"{PROG}: no validation case was run", file=sys.stderr)
        return EXIT_FAILED
    width = max(12, max(len(str(r.get("case", "?"))) for r in results))
    print(f"{'case':<{width}}  result  details")
    n_fail = 0
    for r in results:
        ok = bool(r.get("passed"))
        n_fail += not ok
        details = []
        checks = r.get("checks")
        if checks:  # [{"check", "value", "op", "limit", "ok"}]
            for c in checks:
                mark = "" if c.get("ok", True) else "  <-- FAIL"
                details.append(f"{c.get('check')} = {_fmt(c.get('value'))} (need {c.get('op')} {_fmt(c.get('limit'))})"
                               f"{mark}")
        else:
            tol = r.get("tolerances") or {}
            for k, v in (r.get("metrics") or {}).items():
                details.append(f"{k} = {_fmt(v)}" + (f" (tolerance {_fmt(tol[k])})" if k in tol else ""))
        first, rest = (details[0], details[1:]) if details else ("", [])
        print(f"{str(r.get('case', '?')):<{width}}  {'PASS' if ok else 'FAIL':<6}  {first}")
        for d in rest:
            print(f"{'':<{width}}  {'':<6}  {d}")
    print(f"{len(results) - n_fail}/{len(results)} passed")
    return EXIT_FAILED if n_fail else EXIT_OK


def cmd_bench(args) -> int:
    """`warp-sph bench accuracy`: benchmarks/accuracy/accuracy.py of the source checkout (benchmarks/ is not installed)."""
    import importlib.util

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # warp_sph/cli/ -> the checkout
    path = os.path.join(root, "benchmarks", "accuracy", "accuracy.py")
    if not os.path.exists(path):
        raise ConfigError(f"bench {args.benchmark}: {path} not found (the benchmarks need a source checkout)")
    spec = importlib.util.spec_from_file_location("warp_sph_bench_accuracy", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    about = mod.__doc__.split("\n\n")[0].replace("\n", " ")  # the module docstring's first paragraph
    ap = ArgumentParser(prog=f"{PROG} bench {args.benchmark}", description=about)
    mod.add_arguments(ap)  # one definition of the options: the benchmark's own
    try:
        a = ap.parse_args(args.options)
    except SystemExit as e:  # --help
        return int(e.code or 0) if not isinstance(e.code, str) else EXIT_CONFIG
    if a.device is None:
        a.device = default_device()
    return mod.main_args(a)


