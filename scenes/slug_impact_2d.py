"""2D water slug plunging into a pool: the davinci_jet impact (4 m/s, the seed's model) at 2D cost.

A slug of width W and height 2W falls at speed U (default 4 m/s, the jet's impact speed in the seed) into a pool of
depth H_P = 2.7 H_J (H_J = W = 0.4 m as in davinci_jet) in a free-slip tank 10 W long; c0 = 50 m/s, C_delta = 6,
C_S = 0.18, RK4 at C_ac = 1.5 - the davinci_jet model.  resolution = W / dx.  Metrics: max speed, pressure and
density range of the fluid, the highest non-splash particle away from the impact (far_level; the run-up on the
side walls included).

phases = 2 (docs/multiphase-step.md): the davinci_jet's two-phase set-up in 2D: an air frame frame W thick all round the slug (the
seed's Fig. 6 frame around the jet section) moving with it, and a fraction air_fraction of the slug's lattice sites
air (seeded); air 1.2 kg/m^3, gamma 1.4, c0 = 4.3 c0_w (Phase default), eps_chi = epsilon; the slug starts one frame
and two lattice gaps above the pool.  Extra metrics: air_particles, air_below_surface (air under the far level)."""
import math

import numpy as np

import warp_sph as ws

DESCRIPTION = "2D water slug (W x 2W) at 4 m/s into a pool: the davinci_jet impact in 2D; resolution = W/dx"
DEFAULT_RESOLUTION = 20
T_END = 1.0
SCENE_FIRST = ("phases",)  # `--set phases=2` is this scene's option (the air frame), not Model.phases
OUTPUT_EVERY = 0.025


def build(resolution=None, model_overrides=None, width=0.4, speed=4.0, pool_depth=1.08, tank_length=10.0, g=9.81,
          c0=50.0, phases=1, frame=0.25, air_fraction=0.2, seed=1, epsilon=0.05):
    res = resolution or DEFAULT_RESOLUTION
    phases = int(phases)
    if phases not in (1, 2):
        raise ws.ConfigError(f"slug_impact_2d: phases must be 1 or 2, got {phases!r}")
    for name, val in (("width", width), ("speed", speed), ("pool_depth", pool_depth), ("tank_length", tank_length),
                      ("c0", c0)):
        if not isinstance(val, (int, float)) or not math.isfinite(val) or val <= 0:
            raise ws.ConfigError(f"slug_impact_2d: {name} must be a positive number, got {val!r}")
    if tank_length < 2.0:
        raise ws.ConfigError(f"slug_impact_2d: tank_length (in slug widths) must be at least 2, got {tank_length!r}")
    dx = width / res
    kw = dict(c0=c0, U_max=speed, C_delta=6.0, C_S=0.18, mu=1.0e-3, cfl_acoustic=1.5)
    if phases == 2:
        kw.update(phases=(ws.Phase(name="air", rho0=1.2, gamma=1.4, mu=1.8e-5),), interface_epsilon=epsilon)
    kw.update(model_overrides or {})
    model = ws.Model(**kw)
    scene = ws.Scene(dim=2, dx=dx, gravity=(0.0, -g, 0.0), model=model, name="slug_impact_2d")
    L = tank_length * width
    scene.add_fluid_box((0.0, 0.0), (L, pool_depth), pressure="hydrostatic")
    x0 = 0.5 * (L - width)
    z0 = pool_depth + 2.0 * dx  # two lattice gaps above the pool: the impact starts at once
    fr = 0.0
    if phases == 1:
        scene.add_fluid_box((x0, z0), (x0 + width, z0 + 2.0 * width), velocity=(0.0, -speed, 0.0))
    else:
        fr = max(1, round(frame * width / dx)) * dx
        z0 += fr
        pts = ws.lattice_box(np.array([x0 - fr, z0 - fr, 0.0]), np.array([x0 + width + fr, z0 + 2.0 * width + fr, 0.0]),
                          dx, 2)
        core = ((pts[:, 0] > x0) & (pts[:, 0] < x0 + width) & (pts[:, 1] > z0) & (pts[:, 1] < z0 + 2.0 * width))
        rng = np.random.default_rng(seed)
        ph = np.where(core & (rng.random(len(pts)) >= air_fraction), 0, 1).astype(np.int32)
        scene.add_fluid_particles(pts[:, :2], velocity=(0.0, -speed, 0.0), phase=ph)
    top = z0 + 2.0 * width + fr + pool_depth  # room for the splash
    scene.add_wall_box((0.0, 0.0), (L, top), slip="free")
    m = 6.0 * dx
    scene.set_domain((-m, -m), (L + m, top + m))
    scene.info = {"width": width, "speed": speed, "pool_depth": pool_depth, "tank_length": L,
                  "water_hammer_pressure": model.rho0 * model.c0 * speed}

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        x, v = snap["x"][f], snap["v"][f]
        ph = snap["phase"][f]
        rho0 = np.array([c[0] for c in model.phase_constants()])[ph]
        p, rho = snap["p"][f], snap["rho"][f] / rho0
        far = np.abs(x[:, 0] - 0.5 * L) > 0.35 * L  # the pool away from the impact
        if "lambda" in snap:  # leave out splash (isolated drops and sheets above the pool)
            far &= np.asarray(snap["lambda"])[f] >= model.lambda_splash
        far &= ph == 0
        level = float(x[far, 1].max() + 0.5 * dx) if np.any(far) else float("nan")
        out = {"max_speed": float(np.linalg.norm(v, axis=1).max()), "p_min": float(p.min()), "p_max": float(p.max()),
               "rho_ratio_min": float(rho.min()), "rho_ratio_max": float(rho.max()), "far_level": level}
        if phases == 2:
            air = ph == 1
            sp = np.linalg.norm(v, axis=1)
            out.update({"max_speed_water": float(sp[~air].max()), "max_speed_air": float(sp[air].max()),
                        "air_particles": int(air.sum()),
                        "air_below_surface": int(np.count_nonzero(air & (x[:, 1] < level - 2 * dx)))})
        return out

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
