"""3D two-phase dam break (a GPU timing case): the dam_break_3d water column with air filling the rest
of the closed tank.  Air 1.2 kg/m^3, gamma 1.4, c0 = 4.3 c0_w (docs/model.md#sound-speed), mu_a = 1.8e-5;
resolution = column height / dx.  Air and water are both on the dx lattice (the air is ~(tank - column)/tank of the
particles)."""

import numpy as np

import warp_sph as ws
from warp_sph.scenes.dam_break_3d import column_model

DESCRIPTION = ("3D dam break with air: column 0.4 x 0.6 x 0.6 m of water in a closed 1.6 x 0.6 x 0.8 m tank filled "
               "with air, z up; resolution = column height/dx")
DEFAULT_RESOLUTION = 10
T_END = 0.5
OUTPUT_EVERY = 0.05


def build(resolution=None, model_overrides=None, column=(0.4, 0.6, 0.6), tank=(1.6, 0.6, 0.8), g=9.81, mu=1.0e-3):
    model, dx, H = column_model(resolution or DEFAULT_RESOLUTION, model_overrides, column, g, mu, free_surface=False,
                                phases=(ws.Phase(name="air", rho0=1.2, gamma=1.4, mu=1.8e-5),))
    rho_w, rho_a = model.rho0, model.phases[0].rho0
    top = tank[2]
    pts = ws.lattice_box(np.zeros(3), np.asarray(tank, float), dx, 3)
    water = np.all(pts < np.asarray(column, float), axis=1)
    phase = np.where(water, 0, 1).astype(np.int32)

    def pressure(X):  # air hydrostatic from p = 0 at the lid, water hydrostatic below the air at the column top
        pa = rho_a * g * (top - X[:, 2])
        pw = rho_a * g * (top - H) + rho_w * g * (H - X[:, 2])
        inside = np.all(X < np.asarray(column, float), axis=1)
        return np.where(inside, pw, pa)

    scene = ws.Scene(dim=3, dx=dx, gravity=(0.0, 0.0, -g), model=model, name="dam_break_3d_two_phase")
    scene.add_fluid_particles(pts, pressure=pressure, phase=phase)
    scene.add_wall_box((0.0, 0.0, 0.0), tank, slip="free", faces="all")
    m = 6 * dx + 3 * model.smoothing_length(3, dx)
    scene.set_domain((-m, -m, -m), (tank[0] + m, tank[1] + m, tank[2] + m))
    scene.info = {"column": list(column), "tank": list(tank), "g": g, "n_water": int(water.sum()),
                  "n_air": int((~water).sum())}

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        x, ph = snap["x"][f], snap["phase"][f]
        w = ph == 0
        low = w & (x[:, 2] < 0.1 * H)
        return {"front": float(x[low, 0].max() + 0.5 * dx) if np.any(low) else float("nan"),
                "max_speed_water": float(np.max(np.linalg.norm(snap["v"][f][w], axis=1))),
                "max_speed_air": float(np.max(np.linalg.norm(snap["v"][f][~w], axis=1)))}

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
