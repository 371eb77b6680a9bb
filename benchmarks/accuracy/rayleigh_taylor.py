"""Rayleigh-Taylor (docs/multiphase.md#rayleigh-taylor): the linear growth-rate test and the
nonlinear run with interface pictures.

    python benchmarks/accuracy/rayleigh_taylor.py --device cuda --resolution 100 linear          # sigma vs viscous theory
    python benchmarks/accuracy/rayleigh_taylor.py --device cuda --resolution 100 nonlinear --out runs/rt   # PNGs t = 1, 3, 5

linear: warp_sph.validation.rayleigh_taylor_linear (a0 = 0.005 L, cos mode seeded with the eigenmode velocity, ln of
the vertical-momentum mode fitted over t sqrt(g/L) in [0.1 t_end, t_end]); passes when |sigma/sigma_theory - 1| < 10%.
nonlinear: a0 = 0.15 L sin mode (Grenier set-up) to t sqrt(g/L) = 5; heavy fluid drawn dark blue, light fluid orange
(one square of side dx per particle, matplotlib: the `charts` extra), written as rt_t1.png, rt_t3.png, rt_t5.png
(+ rt_nonlinear.json with the interface extent per output)."""
import argparse
import os
import sys

import numpy as np

import warp_sph as ws
from warp_sph import Kind, scenes
from warp_sph import validation as V
from warp_sph.io.hdf5 import atomic_write_json
from warp_sph.model import model_settings
from warp_sph.render.figure import DPI, new_figure, require_matplotlib, save_figure

COMMAND = "benchmarks/accuracy/rayleigh_taylor.py nonlinear"
HEAVY = (25 / 255, 60 / 255, 140 / 255)
LIGHT = (245 / 255, 160 / 255, 60 / 255)


def interface_picture(x, heavy, L, dx, title, path, px_per_unit):
    """The two fluids in the box [0, L] x [0, 2 L]: a square of side dx per particle (x (N, >=2) [m]; heavy (N,)
    bool: dark blue, else orange) at px_per_unit pixels per metre, equal scales, axes in units of L.  Returns path."""
    pw, ph = int(round(L * px_per_unit)), int(round(2 * L * px_per_unit))
    left, bottom, top, right = 60, 45, 30, 20
    fig = new_figure(pw + left + right, ph + bottom + top, COMMAND)
    W, H = pw + left + right, ph + bottom + top
    ax = fig.add_axes((left / W, bottom / H, pw / W, ph / H))
    side = dx * px_per_unit * 72.0 / DPI  # marker side [pt]
    ax.scatter(x[:, 0] / L, x[:, 1] / L, s=side**2, marker="s", linewidths=0,
               c=np.where(np.asarray(heavy)[:, None], np.array(HEAVY), np.array(LIGHT)))
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(0.0, 2.0)
    ax.set_aspect("equal")
    ax.set_xlabel("x / L")
    ax.set_ylabel("y / L")
    ax.set_title(title, fontsize=10)
    return save_figure(fig, path)


def nonlinear(device, resolution, out, t_end=5.0, picture_times=(1.0, 3.0, 5.0), model=None):
    scene = scenes.load("rayleigh_taylor_2d", resolution=resolution, model=model, a0=0.15, mode="sin")
    L = scene.info["L"]
    tu = scene.info["time_unit"]
    sim = ws.Simulation(scene, device=device, quiet=True)
    os.makedirs(out, exist_ok=True)
    ppu = max(200.0, 3.0 * resolution) / L  # ~3 pixels per particle spacing
    record = []

    def picture(s):
        t = s.time / tu
        snap = s.snapshot()
        m = scene.metrics(snap)
        record.append({"t": t, **m})
        for tp in picture_times:
            if abs(t - tp) < 1e-6 * max(1.0, tp):
                f = snap["kind"] == Kind.FLUID
                path = interface_picture(snap["x"][f], snap["phase"][f] == 0, L, snap["dx"],
                                         f"t sqrt(g/L) = {tp:g}", os.path.join(out, f"rt_t{tp:g}.png"),
                                         ppu)
                print(f"t sqrt(g/L) = {t:.2f}: {path}  heavy min y {m['heavy_min_y']:.3f} L, light max y "
                      f"{m['light_max_y']:.3f} L", flush=True)

    status = "ok"
    try:
        sim.run(t_end=t_end * tu, output_every=1.0 * tu, callback=picture)
    except ws.SimulationBlowUp as e:
        status = "blew_up: " + str(e).splitlines()[0]
    res = {"resolution": resolution, "device": str(device), "status": status, "t_reached": sim.time / tu,
           "steps": sim.step_count, "wall_seconds": sim.wall_seconds, "outputs": record}
    atomic_write_json(os.path.join(out, "rt_nonlinear.json"), res)
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["linear", "nonlinear", "both"])
    ap.add_argument("--device", default="cuda")
    ap.add_argument("--resolution", type=int, default=100, help="L/dx")
    ap.add_argument("--out", default="runs/rayleigh_taylor")
    ap.add_argument("--t-end", type=float, default=None, help="linear: fit window end (default 0.9); nonlinear: 5")
    ap.add_argument("--a0", type=float, default=0.005,
                    help="linear: initial amplitude / L (docs/validation.md#rayleigh-taylor: 0.005)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="Model override")
    a = ap.parse_args(argv)
    model = model_settings(a.set)
    if a.what in ("nonlinear", "both"):
        require_matplotlib(COMMAND)  # the pictures: refused before the runs
    os.makedirs(a.out, exist_ok=True)
    ok = True
    if a.what in ("linear", "both"):
        r = V.rayleigh_taylor_linear(a.device, resolution=a.resolution, model=model, a0=a.a0,
                                     **({"t_end": a.t_end} if a.t_end else {}))
        m = r["metrics"]
        print(f"RT linear L/dx = {a.resolution}, a0 = {a.a0} L: sigma {m['sigma']:.4f}, theory {m['sigma_theory']:.4f} "
              f"(inviscid {m['sigma_inviscid']:.4f}), ratio {m['sigma'] / m['sigma_theory']:.4f} -> "
              f"{'PASS' if r['passed'] else 'FAIL'} ({r.get('steps')} steps, {r['wall_seconds']:.0f} s)", flush=True)
        atomic_write_json(os.path.join(a.out, "rt_linear.json"), r)
        ok &= r["passed"]
    if a.what in ("nonlinear", "both"):
        r = nonlinear(a.device, a.resolution, a.out, t_end=a.t_end or 5.0, model=model)
        print(f"RT nonlinear L/dx = {a.resolution}: {r['status']}, t {r['t_reached']:.2f}, {r['steps']} steps, "
              f"{r['wall_seconds']:.0f} s", flush=True)
        ok &= r["status"] == "ok"
    return 0 if ok else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ws.ConfigError as e:  # e.g. no matplotlib: one line, exit 2
        print(f"rayleigh_taylor.py: error: {e}", file=sys.stderr)
        sys.exit(2)
