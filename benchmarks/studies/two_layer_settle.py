"""Diagnostic driver for the two-layer tank at rest (docs/multiphase.md#two-layer-tank): runs a scene on the CPU with an optional
settling phase done from the host between batches of steps (not a solver option):
  --ramp T    gravity ramped up over t_damp = T sqrt(H/g) with the Adami 2012 profile g(t) = g 0.5 (sin((-0.5 +
              t/t_damp) pi) + 1), set on the solver's SPHParams every --chunk steps (use with the scene parameter
              initial_pressure=zero, i.e. --scene-set initial_pressure=zero)
  --tau S --damp-until T   fluid velocities multiplied by exp(-chunk dt / tau) every --chunk steps while
              t sqrt(g/H) < T
and prints, at each output, the scene's metrics plus per phase the max / rms / 95th-percentile |u|/sqrt(gH) and where
the fastest particle sits (wall, corner, interface band of +-3 dx, lid = top of the fluid).  Results:
docs/multiphase.md#two-layer-tank (settling levers).
  python benchmarks/studies/two_layer_settle.py two_layer_hydrostatic_2d --res 20 --t-end 2 --every 0.25 \
      [--set KEY=VALUE] [--scene-set KEY=VALUE] [--ramp T] [--tau S --damp-until T] [--air-c0 C] [--json F]"""
import argparse
import importlib
import json
import math
import time

import numpy as np
import warp as wp

import warp_sph as ws
from warp_sph import Kind
from warp_sph.model import coerce_model_value
from warp_sph.simulation import Simulation

ap = argparse.ArgumentParser()
ap.add_argument("scene", default="two_layer_hydrostatic_2d")
ap.add_argument("--res", type=int, default=20)
ap.add_argument("--t-end", type=float, default=2.0, help="in sqrt(H/g)")
ap.add_argument("--every", type=float, default=0.25, help="output interval in sqrt(H/g)")
ap.add_argument("--set", action="append", default=[])
ap.add_argument("--scene-set", action="append", default=[])
ap.add_argument("--ramp", type=float, default=0.0, help="gravity ramp time t_damp (Adami 2012), sqrt(H/g) units")
ap.add_argument("--tau", type=float, default=0.0, help="velocity damping time scale [s] during --damp-until")
ap.add_argument("--damp-until", type=float, default=0.0, help="sqrt(H/g) units")
ap.add_argument("--chunk", type=int, default=5, help="steps between ramp/damping updates")
ap.add_argument("--json", default=None)
ap.add_argument("--air-c0", type=float, default=None)
a = ap.parse_args()

mod = importlib.import_module(f"warp_sph.scenes.{a.scene}")
ov = {}
for s in a.set:
    k, v = s.split("=", 1); ov[k] = coerce_model_value(k, v)
sk = {}
for s in a.scene_set:
    k, v = s.split("=", 1)
    try: sk[k] = float(v)
    except ValueError: sk[k] = v
if a.air_c0: ov["phases"] = (ws.Phase(name="air", rho0=1.2, gamma=1.4, mu=1.8e-5, c0=a.air_c0),)
scene = mod.build(resolution=a.res, model_overrides=ov, **sk)
H, g = scene.info["H"], scene.info["g"]
T = math.sqrt(H / g); U = math.sqrt(g * H); dx = scene.dx
ws_init = ws  # noqa
sim = Simulation(scene, device="cpu", quiet=True)
prm = sim.solver.prm
g_vec = np.array(scene.gravity, float)

def gfac(t):
    if a.ramp <= 0 or t >= a.ramp * T: return 1.0
    return 0.5 * (math.sin((-0.5 + t / (a.ramp * T)) * math.pi) + 1.0)

def where(x, lo, hi, zi):
    d = [x[0] - lo[0], hi[0] - x[0], x[1] - lo[1], hi[1] - x[1]]
    tags = []
    near = [i for i, di in enumerate(d) if di < 3 * dx]
    names = ["left", "right", "bottom", "lid"]
    if len(near) >= 2: tags.append("corner:" + "+".join(names[i] for i in near))
    elif near: tags.append(names[near[0]])
    if zi is not None and abs(x[1] - zi) < 3 * dx: tags.append("interface")
    return ",".join(tags) or "bulk"

hist = []
wall0 = time.perf_counter()
def record():
    snap = sim.snapshot()
    m = scene.metrics(snap) if scene.metrics else {}
    f = snap["kind"] == Kind.FLUID
    x, v, ph = snap["x"][f], snap["v"][f], snap["phase"][f]
    sp = np.linalg.norm(v, axis=1) / U
    lo, hi = x.min(0), x.max(0)
    zi = None
    if np.any(ph == 1): zi = x[ph == 0, 1].max()
    row = {"t": sim.time / T, "step": sim.step_count, "wall": time.perf_counter() - wall0, "g": gfac(sim.time)}
    row.update({k: v for k, v in m.items() if isinstance(v, (int, float))})
    for p in np.unique(ph):
        s = ph == p
        i = np.argmax(np.where(s, sp, -1))
        row[f"max{p}"] = float(sp[i]); row[f"rms{p}"] = float(np.sqrt(np.mean(sp[s] ** 2)))
        row[f"loc{p}"] = where(x[i], lo, hi, zi) + f"@({x[i,0]:.3f},{x[i,1]:.3f})"
        # 95th percentile
        row[f"p95_{p}"] = float(np.percentile(sp[s], 95))
    hist.append(row)
    keys = ["t", "step", "wall", "g"] + [k for k in row if k.startswith(("max_speed", "interface_flat", "interface_pressure", "bottom_pressure"))]
    print(" ".join(f"{k}={row[k]:.4g}" if isinstance(row[k], float) else f"{k}={row[k]}" for k in keys), "|",
          " ".join(f"ph{p}: max {row[f'max{p}']:.2e} rms {row[f'rms{p}']:.2e} p95 {row[f'p95_{p}']:.2e} {row[f'loc{p}']}" for p in np.unique(ph)), flush=True)

record()
n_out = int(round(a.t_end / a.every))
for k in range(1, n_out + 1):
    t_out = k * a.every * T
    while sim.time < t_out * (1 - 1e-9):
        gf = gfac(sim.time)
        prm.gravity = wp.vec3(*(g_vec * gf).tolist())
        sim.advance(a.chunk, t_target=t_out)
        if a.tau > 0 and sim.time < a.damp_until * T:
            dt = sim._dt_last_nonzero
            st = sim.solver.state
            vv = st.v.numpy(); kk = st.kind.numpy()
            vv[: st.n][kk[: st.n] == 0] *= math.exp(-a.chunk * dt / a.tau)
            st.v.assign(vv)
        if sim.dt <= 0: break
    prm.gravity = wp.vec3(*(g_vec * gfac(sim.time)).tolist())
    record()
print(f"wall {time.perf_counter()-wall0:.1f} s, steps {sim.step_count}")
if a.json: json.dump(hist, open(a.json, "w"), indent=1)
