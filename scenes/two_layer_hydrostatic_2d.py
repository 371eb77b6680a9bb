"""Two-layer hydrostatic tank (docs/multiphase.md#two-layer-tank): water of depth H under an air layer,
closed tank at rest.
Checks spurious interface currents, pressure continuity across the interface and interface flatness."""
import math

import numpy as np

import warp_sph as ws
from warp_sph.analysis import linear_fit

DESCRIPTION = "2D closed tank, water depth H = 1 m under 0.5 H of air (density ratio 833), width H; resolution = H/dx"
DEFAULT_RESOLUTION = 20
T_END = 10.0 * math.sqrt(1.0 / 9.81)
OUTPUT_EVERY = T_END / 10


def build(resolution=None, model_overrides=None, H=1.0, g=9.81, air_depth=0.5, width=1.0, initial_pressure="hydrostatic",
          lid_pressure=0.0):
    """initial_pressure: "hydrostatic" (docs/model.md#eos: rho and mass of each phase from the hydrostatic pressure)
    or "zero" (rho = rho0, for a start with gravity ramped up from 0).  lid_pressure: gauge pressure of the air at the
    lid [Pa] (a closed tank's pressure level is free; > 0 keeps the air's pressure away from 0, where the tensile
    switch p_j + |p_i| is one-sided)."""
    if initial_pressure not in ("hydrostatic", "zero"):
        raise ws.ConfigError(f"initial_pressure must be 'hydrostatic' or 'zero', got {initial_pressure!r}")
    res = resolution or DEFAULT_RESOLUTION
    dx = H / res
    Ha, W = air_depth * H, width * H
    c0 = 10.0 * math.sqrt(g * (H + Ha))
    kw = dict(c0=c0, U_max=0.1 * math.sqrt(g * H), phases=(ws.Phase(name="air", rho0=1.2, gamma=1.4, mu=1.8e-5),),
              mu=1.0e-3, free_surface=False)
    kw.update(model_overrides or {})
    model = ws.Model(**kw)
    rho_w, rho_a = model.rho0, model.phases[0].rho0
    top = H + Ha
    scene = ws.Scene(dim=2, dx=dx, gravity=(0.0, -g, 0.0), model=model, name="two_layer_hydrostatic_2d")
    z = 1.0 if initial_pressure == "hydrostatic" else 0.0
    p0 = float(lid_pressure)
    scene.add_fluid_box((0.0, 0.0), (W, H), pressure=lambda X: p0 + z * (rho_a * g * Ha + rho_w * g * (H - X[:, 1])),
                        phase=0)
    scene.add_fluid_box((0.0, H), (W, top), pressure=lambda X: p0 + z * rho_a * g * (top - X[:, 1]), phase=1)
    scene.add_wall_box((0.0, 0.0), (W, top), slip="free", faces="all")
    m = 5 * dx + 2.0 * model.smoothing_length(2, dx) * 2
    scene.set_domain((-m, -m), (W + m, top + m))
    scene.info = {"H": H, "g": g, "air_depth": Ha, "width": W, "rho_water": rho_w, "rho_air": rho_a,
                  "time_unit": math.sqrt(H / g), "density_ratio": rho_w / rho_a}
    ref_u = math.sqrt(g * H)
    # the interface's initial height: the top water row of the lattice as built (not the first snapshot a run sees,
    # which after a restart is the restart time)
    state = {"z0": (math.floor(H / dx + 1e-6) - 0.5) * dx}

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        x, p, ph = snap["x"][f], snap["p"][f], snap["phase"][f]
        v = snap["v"][f]
        water, air = ph == 0, ph == 1
        # interface: top water particle of each lattice column (away from the side walls)
        cols = np.floor(x[:, 0] / dx).astype(int)
        inner = (x[:, 0] > 3 * dx) & (x[:, 0] < W - 3 * dx)
        if not np.any(water & inner):  # a coarse tank (W < 7 dx): every column
            inner = np.ones(len(x), bool)
        tops = [x[water & inner & (cols == c), 1].max() for c in np.unique(cols[water & inner])]
        tops = np.array(tops) if tops else np.full(1, np.nan)  # no water left: NaN metrics, not an exception
        # pressure each side of the interface from a linear fit per phase, away from the interface band
        R = 2.0 * snap["h"]
        zi = float(tops.mean()) + 0.5 * dx
        bw = water & inner & (x[:, 1] < zi - R) & (x[:, 1] > R)
        ba = air & inner & (x[:, 1] > zi + R) & (x[:, 1] < top - R)
        aw, bw_, _ = linear_fit(x[bw, 1], p[bw]) if np.count_nonzero(bw) > 3 else (np.nan, np.nan, 0)
        aa, ba_, _ = linear_fit(x[ba, 1], p[ba]) if np.count_nonzero(ba) > 3 else (np.nan, np.nan, 0)

        def vmax(sel):
            return float(np.linalg.norm(v[sel], axis=1).max() / ref_u) if np.any(sel) else float("nan")

        return {
            "max_speed_water": vmax(water),
            "max_speed_air": vmax(air),
            "interface_flatness_dx": float((tops.max() - tops.min()) / dx),
            "interface_drift_dx": float(abs(tops.mean() - state["z0"]) / dx),
            "interface_pressure_jump": float(abs((aw + bw_ * zi) - (aa + ba_ * zi)) / (rho_w * g * H)),
            "bottom_pressure_ratio": float((aw - p0 - rho_a * g * Ha) / (rho_w * g * H)),
            "mixed_particles": int(np.count_nonzero(air & (x[:, 1] < zi - 2 * dx))
                                   + np.count_nonzero(water & (x[:, 1] > zi + 2 * dx))),
        }

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
