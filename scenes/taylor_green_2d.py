"""2D Taylor-Green vortex in a periodic unit box (docs/validation.md#taylor-green); resolution = particles per side."""

import numpy as np

import warp_sph as ws
from warp_sph.reference import taylor_green_2d_decay, taylor_green_2d_pressure, taylor_green_2d_velocity

DESCRIPTION = "2D Taylor-Green vortex, periodic [0,1]^2, U = 1, Re = 100; resolution = particles per side"
DEFAULT_RESOLUTION = 64
T_END = 1.0
OUTPUT_EVERY = 0.1


def build(resolution=None, model_overrides=None, Re=100.0, U=1.0, rho0=1000.0, mach=0.1):
    n = int(resolution or DEFAULT_RESOLUTION)
    L = 1.0
    dx = L / n
    mu = rho0 * U * L / Re
    kw = dict(rho0=rho0, c0=U / mach, mu=mu, U_max=U, free_surface=False)
    kw.update(model_overrides or {})
    model = ws.Model(**kw)
    scene = ws.Scene(dim=2, dx=dx, model=model, name="taylor_green_2d")
    scene.add_fluid_box(
        (0.0, 0.0), (L, L),
        velocity=lambda X: taylor_green_2d_velocity(X, 0.0, U, Re),
        pressure=lambda X: taylor_green_2d_pressure(X, 0.0, U, Re, rho0),
    )
    scene.set_periodic(x=True, y=True)
    scene.set_domain((0.0, 0.0), (L, L))
    scene.info = {"Re": Re, "U": U, "L": L}

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        v = snap["v"][f].astype(np.float64)
        t = float(snap["time"])
        exact = taylor_green_2d_velocity(snap["x"][f].astype(np.float64), t, U, Re)[:, :2]
        umax = float(np.max(np.linalg.norm(v, axis=1)))
        # exact maximum sampled at the particle positions (removes the lattice-sampling bias of the max)
        ref = float(np.max(np.linalg.norm(exact, axis=1)))
        return {
            "max_speed": umax,
            "max_speed_exact": ref,
            "max_speed_analytic": U * taylor_green_2d_decay(t, Re),
            "decay_error": umax / ref - 1.0,
            "l1_velocity_error": float(np.mean(np.linalg.norm(v - exact, axis=1)) / U),
            "lambda_min": float(snap["lambda"][f].min()),
        }

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
