"""3D Taylor-Green vortex, Re = 1600: kinetic energy and dissipation against the spectral DNS.

    python benchmarks/accuracy/tgv3d.py --device cuda --resolution 64 --resolution 128 --les both --t-end 20
    python benchmarks/accuracy/tgv3d.py --device cpu --resolution 8 --t-end 0.03 --output-every 0.01   # smoke test

For each resolution N (particles per side) and LES setting it runs scene taylor_green_3d and records E_k(t)
(per unit mass, 0.125 V0^2 at t = 0), the dissipation -dE_k/dt (central differences of the output series) and
2 nu <zeta> (enstrophy, from the SPH vorticity).  Compared with the reference peak of the 512^3 pseudo-spectral DNS
(HiOCFD C3.5, Hillewaert 2013; docs/validation.md#tgv3d): eps_max = 1.28575e-2 at t = 8.97; acceptance (proposed): at
128^3 eps_max within 15% and t(eps_max) within 0.5.  With --reference FILE (the workshop's spectral_Re1600_512.gdiag: t,
E_k, -dE/dt, enstrophy) the relative L2 misfits of E_k(t) and eps(t) are added.
Closures (--les): "default": the product defaults (decision 020: no mu^T, h = 2 dx, LES delta-term); "on": the
paper's delta-LES-SPH (Smagorinsky C_S = 0.18, h = 1.5 dx: R = l = 3 dx); "off": classical delta-SPH (delta = 0.1),
C_S = 0 at the paper's kernel; "sigma": Nicoud's sigma model for mu^T at the paper's kernel.  Writes
OUT/tgv3d_<device>.json.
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
from warp_sph.io.hdf5 import atomic_write_json

COMMAND = "benchmarks/accuracy/tgv3d.py"
EPS_MAX_REF = 1.28575e-2  # the HiOCFD 512^3 spectral DNS (docs/validation.md#tgv3d)
T_EPS_MAX_REF = 8.97
EK0_REF = 0.125
EPS0_REF = 0.75 / 1600.0  # nu <|omega|^2> at t = 0, from the initial field
# the closures of the study (docs/validation.md#tgv3d-laminar): the product default, the paper's delta-LES-SPH, and at
# the paper's kernel (h = 1.5 dx) classical delta-SPH without mu^T and the sigma model
PAPER = {"h_factor": 1.5, "C_S": 0.18}
LES = {"default": {}, "on": PAPER, "off": {"h_factor": 1.5, "density_diffusion": "classical", "delta": 0.1, "C_S": 0.0},
       "sigma": dict(PAPER, sgs_model="sigma")}


def dissipation(t, e):
    """-dE/dt by central differences (one-sided at the ends)."""
    t, e = np.asarray(t, float), np.asarray(e, float)
    if len(t) < 2:
        return np.full(len(t), np.nan)
    return -np.gradient(e, t)


def peak(t, eps):
    """(eps_max, t at eps_max) with a parabola through the largest sample and its neighbours."""
    eps = np.asarray(eps, float)
    if not np.any(np.isfinite(eps)):
        return float("nan"), float("nan")
    k = int(np.nanargmax(eps))
    if 0 < k < len(eps) - 1:
        c = np.polyfit(t[k - 1:k + 2], eps[k - 1:k + 2], 2)
        if c[0] < 0:
            tp = -c[1] / (2 * c[0])
            return float(np.polyval(c, tp)), float(tp)
    return float(eps[k]), float(t[k])


def read_reference(path):
    rows = [ln.split() for ln in open(path) if ln.strip() and not ln.lstrip().startswith(("#", "%"))]
    a = np.array([[float(v) for v in r[:4]] for r in rows if len(r) >= 3])
    return {"t": a[:, 0], "E_k": a[:, 1], "eps": a[:, 2]}


def run_one(n, les, device, t_end, output_every, on_partial=None, partial_every=10):
    """Run N^3 with LES on/off to t_end with the scene's metrics every output_every, on snapshots in
    the solver's order (E_k and the enstrophy are sums: the id reorder, seconds per output at 128^3, is not needed);
    on_partial(result so far) every `partial_every` outputs (a run cut short by a time limit keeps its history).
    run_wall_seconds counts the stepping only; wall_seconds includes the outputs."""
    scene = scenes.load("taylor_green_3d", resolution=n, model=LES[les])
    metrics, scene.metrics = scene.metrics, None  # the outputs are taken here, between runs without outputs
    sim = ws.Simulation(scene, device=device, quiet=True)
    t0 = time.perf_counter()
    blew = None

    def output():
        sim.metrics_history.append(dict({"time": sim.time}, **metrics(sim.snapshot(order="solver"))))
        if on_partial is not None and len(sim.metrics_history) % partial_every == 0:
            on_partial(_result(sim, n, les, time.perf_counter() - t0, None, complete=False))

    try:
        output()
        k = 1
        while True:
            t_out = min(k * output_every, t_end)
            sim.run(t_end=t_out)
            output()
            if t_out >= t_end:
                break
            k += 1
    except ws.SimulationBlowUp as e:
        blew = " ".join(str(e).splitlines()[:2])
    except KeyboardInterrupt:  # a time limit (timeout -s INT): keep the outputs taken so far, marked incomplete
        print(f"[tgv3d] {n}^3 LES {les}: interrupted at t = {sim.time:.3f}", flush=True)
        return _result(sim, n, les, time.perf_counter() - t0, None, complete=False)
    return _result(sim, n, les, time.perf_counter() - t0, blew)


def _result(sim, n, les, wall, blew, complete=True):
    hist = sim.metrics_history
    t = np.array([m["t"] for m in hist])
    ek = np.array([m["E_k"] for m in hist])
    eps = dissipation(t, ek)
    eps_z = np.array([m.get("eps_enstrophy", np.nan) for m in hist])
    emax, tmax = peak(t, eps) if len(t) > 2 else (float("nan"), float("nan"))
    run_wall = sim.wall_seconds
    return {"resolution": n, "les": les, "complete": complete, "particles": sim.n_fluid, "steps": sim.step_count,
            "wall_seconds": wall, "run_wall_seconds": run_wall, "blow_up": blew,
            "particle_steps_per_second": sim.n_fluid * sim.step_count / max(run_wall, 1e-9),
            "t": t.tolist(), "E_k": ek.tolist(), "eps": eps.tolist(), "eps_enstrophy": eps_z.tolist(),
            "E_k0": float(ek[0]) if len(ek) else float("nan"),
            "eps_max": emax, "t_eps_max": tmax,
            "eps_max_error": emax / EPS_MAX_REF - 1.0, "t_eps_max_error": tmax - T_EPS_MAX_REF}


def misfits(r, ref):
    t = np.asarray(r["t"])
    use = (t >= ref["t"][0]) & (t <= ref["t"][-1])
    if np.count_nonzero(use) < 2:
        return {}
    out = {}
    for key, rk in (("E_k", "E_k"), ("eps", "eps")):
        y = np.asarray(r[key])[use]
        yr = np.interp(t[use], ref["t"], ref[rk])
        ok = np.isfinite(y)
        out[f"{key}_relative_l2"] = float(np.linalg.norm(y[ok] - yr[ok]) / max(np.linalg.norm(yr[ok]), 1e-30))
    return out


def chart(results, ref, base, device_name):
    """-dE_k/dt against t per run (and the reference curve, or its peak) as PNG + SVG."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # chart.py beside it
    from chart import line_chart

    cards = sorted({r.get("device_name", device_name) for r in results})
    mixed = len(cards) > 1  # runs from several cards: each line names its card, the title lists them

    def label(r):
        card = r.get("device_name", device_name).replace("NVIDIA ", "")
        return f"{r['resolution']}^3 LES {r['les']}" + (f" ({card})" if mixed else "")

    series = [{"label": label(r), "points": [(t, e, "") for t, e in zip(r["t"], r["eps"], strict=True)]}
              for r in results]
    if ref is not None:
        step = max(1, len(ref["t"]) // 200)
        points = [(t, e, "") for t, e in zip(ref["t"][::step], ref["eps"][::step], strict=True)]
        series.append({"label": "spectral DNS 512^3", "points": points})
    series.append({"label": "reference peak", "points": [(T_EPS_MAX_REF, EPS_MAX_REF, "8.97, 0.01286")]})
    title_cards = ", ".join(c.replace("NVIDIA ", "") for c in cards) if mixed else device_name
    line_chart(series, f"Taylor-Green 3D, Re 1600: -dE/dt ({title_cards})", "t V0/L", "-dE_k/dt",
               base + ".png", base + ".svg", command=COMMAND)


def _clean(o):
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list):
        return [_clean(v) for v in o]
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    return o


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--resolution", type=int, action="append", help="particles per side (repeatable; default 64)")
    ap.add_argument("--les", choices=("default", "on", "off", "sigma", "both", "all"), default="both",
                    help="closure(s): default (the product's), on (the paper's delta-LES-SPH), off (classical delta, no "
                    "mu^T), sigma, both = default+on, all")
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--output-every", type=float, default=0.1)
    ap.add_argument("--reference", default=None, help="spectral_Re1600_512.gdiag (t, E_k, -dE/dt, enstrophy)")
    ap.add_argument("--out", default="benchmarks/results")
    a = ap.parse_args(argv)
    from warp_sph.device import resolve_device
    from warp_sph.render.figure import require_matplotlib

    require_matplotlib(COMMAND)  # the chart at the end: refused now rather than after the runs
    ref = read_reference(a.reference) if a.reference else None

    dev = resolve_device(a.device)
    os.makedirs(a.out, exist_ok=True)
    base = os.path.join(a.out, f"tgv3d_{dev.alias.split(':')[0]}")
    path = base + ".json"
    closures = {"both": ("default", "on"), "all": ("default", "on", "off", "sigma")}.get(a.les, (a.les,))
    runs = [(n, les) for n in (a.resolution or [64]) for les in closures]
    results = []
    if os.path.exists(path):  # earlier runs (other resolutions / LES settings) are kept, each with its card
        old = json.load(open(path))
        results = [dict(r, device_name=r.get("device_name", old.get("device_name")))
                   for r in old.get("results", []) if (r["resolution"], r["les"]) not in runs]

    def save(extra=()):
        atomic_write_json(path, _clean({"device": dev.alias, "device_name": dev.name, "date": time.strftime("%Y-%m-%d"),
                                        "reference": {"eps_max": EPS_MAX_REF, "t_eps_max": T_EPS_MAX_REF,
                                                      "E_k0": EK0_REF, "eps0": EPS0_REF, "file": a.reference},
                                        "results": results + list(extra)}))

    for n, les in runs:
        r = run_one(n, les, a.device, a.t_end, a.output_every,
                    on_partial=lambda part: save([dict(part, device_name=dev.name)]))
        r["device_name"] = dev.name
        if ref is not None:
            r.update(misfits(r, ref))
        results.append(r)
        save()
        print(f"[tgv3d] {n}^3 LES {les}: E_k(0) = {r['E_k0']:.5f} (ref {EK0_REF}), eps_max = {r['eps_max']:.4e} "
              f"({100 * r['eps_max_error']:+.1f}%) at t = {r['t_eps_max']:.2f} ({r['t_eps_max_error']:+.2f}); "
              f"{r['steps']} steps, {r['run_wall_seconds']:.1f} s, {r['particle_steps_per_second']:.3e} p-steps/s"
              + (f"  BLOW-UP {r['blow_up']}" if r["blow_up"] else ""), flush=True)
    print(f"[tgv3d] wrote {path}")
    chart(results, ref, base, dev.name)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ws.ConfigError as e:  # e.g. no matplotlib: one line, exit 2
        print(f"{COMMAND}: error: {e}", file=sys.stderr)
        sys.exit(2)
