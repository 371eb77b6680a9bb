"""3D dam break: a water column H x W x H/... in a tank, z up (benchmark scene). resolution = column height / dx."""
import math

import numpy as np

import warp_sph as ws

DESCRIPTION = "3D dam break, column 0.4 x 0.6 x 0.6 m in a 1.6 x 0.6 x 0.8 m tank, z up; resolution = column height/dx"
DEFAULT_RESOLUTION = 20
T_END = 0.5
OUTPUT_EVERY = 0.05


def column_model(resolution, model_overrides, column, g, mu, **extra):
    """(Model, dx, H) of a dam break of column height H = column[2] at resolution H/dx: c0 = 10 sqrt(2 g H),
    U_max = 2 sqrt(g H); `extra` Model fields before the user's overrides (the two-phase scene's air)."""
    if len(column) != 3 or not all(isinstance(c, (int, float)) and math.isfinite(c) and c > 0 for c in column):
        raise ws.ConfigError(f"column must be 3 positive lengths [m] (x, y, z), got {column!r}")
    H = column[2]
    dx = H / (resolution or DEFAULT_RESOLUTION)
    kw = dict(c0=10.0 * math.sqrt(2.0 * g * H), mu=mu, U_max=2.0 * math.sqrt(g * H), **extra)
    kw.update(model_overrides or {})
    return ws.Model(**kw), dx, H


def build(resolution=None, model_overrides=None, column=(0.4, 0.6, 0.6), tank=(1.6, 0.6, 0.8), g=9.81, mu=1.0e-3):
    model, dx, H = column_model(resolution, model_overrides, column, g, mu)
    scene = ws.Scene(dim=3, dx=dx, gravity=(0.0, 0.0, -g), model=model, name="dam_break_3d")
    scene.add_fluid_box((0.0, 0.0, 0.0), column, pressure="hydrostatic")
    scene.add_wall_box((0.0, 0.0, 0.0), tank, slip="free")
    m = max(0.25 * max(tank), 6.0 * dx)  # room for the wall layers at coarse resolutions
    scene.set_domain((-m, -m, -m), (tank[0] + m, tank[1] + m, tank[2] + 2 * m))
    scene.info = {"column": list(column), "tank": list(tank), "g": g}

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        x = snap["x"][f]
        low = x[:, 2] < 0.1 * H
        return {"front": float(x[low, 0].max() + 0.5 * dx) if np.any(low) else float("nan"),
                "max_speed": float(np.max(np.linalg.norm(snap["v"][f], axis=1)))}

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
