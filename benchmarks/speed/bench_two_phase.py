"""Step time of the 3D two-phase dam break: `dam_break_3d_two_phase` at the given resolutions,
default Performance settings, `--steps` steps after a warm-up.

    python benchmarks/speed/bench_two_phase.py --device cuda --resolutions 40,60,80 --steps 50 [--json out.json]

Prints fluid particles (water + air), ms per step and fluid particle-steps/s; the time step itself (s) is printed too,
since the interface limit c_w sqrt(rho_w/rho_a) (resolve.acoustic_speed) sets it."""
import argparse
import json
import time

import warp as wp

import warp_sph as ws
from warp_sph import scenes

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cuda")
ap.add_argument("--resolutions", default="40,60")
ap.add_argument("--steps", type=int, default=50)
ap.add_argument("--json", default=None)
a = ap.parse_args()
out = []
for res in [int(r) for r in a.resolutions.split(",")]:
    scene = scenes.load("dam_break_3d_two_phase", resolution=res)
    sim = ws.Simulation(scene, device=a.device, quiet=True)
    sim.snapshot()
    sim.advance(5)  # compile, graph capture, first reorder
    wp.synchronize_device(sim.device)
    t0 = time.perf_counter()
    sim.advance(a.steps)
    wp.synchronize_device(sim.device)
    dt_wall = time.perf_counter() - t0
    m = scene.metrics(sim.snapshot())
    r = {"resolution": res, "fluid": sim.n_fluid, "water": scene.info["n_water"], "air": scene.info["n_air"],
         "particles": sim.pset.n, "steps": a.steps, "ms_per_step": 1e3 * dt_wall / a.steps,
         "particle_steps_per_s": sim.n_fluid * a.steps / dt_wall, "dt": sim.time / (5 + a.steps),
         "max_speed_water": m["max_speed_water"], "max_speed_air": m["max_speed_air"], "device": str(sim.device)}
    out.append(r)
    print(f"res {res}: fluid {r['fluid']:,} (water {r['water']:,}, air {r['air']:,}), {r['ms_per_step']:.2f} ms/step, "
          f"{r['particle_steps_per_s']:.3e} particle-steps/s, dt {r['dt']:.3g} s", flush=True)
    if a.json:
        json.dump(out, open(a.json, "w"), indent=1)
