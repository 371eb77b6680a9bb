"""Plane Poiseuille flow (Morris et al. 1997; docs/validation.md#poiseuille): plates y = 0 and L, periodic x, body
force F.  resolution = particles across the channel."""

import numpy as np

import warp_sph as ws
from warp_sph.reference import poiseuille_velocity

DESCRIPTION = "2D Poiseuille flow, L = 1 mm, nu = 1e-6, F = 2e-4 m/s^2 (Re = 0.025); resolution = particles across"
DEFAULT_RESOLUTION = 40
T_END = 1.0
OUTPUT_EVERY = 0.05


def build(resolution=None, model_overrides=None, L=1.0e-3, nu=1.0e-6, F=2.0e-4, rho0=1000.0, length_cells=16):
    n = int(resolution or DEFAULT_RESOLUTION)
    dx = L / n
    umax = F * L * L / (8.0 * nu)
    # Morris operator: exact on the lattice layers of this laminar flow (eq. 4 is 4% weak there, see Model)
    kw = dict(rho0=rho0, c0=10.0 * umax, mu=rho0 * nu, U_max=umax, free_surface=False, wall_pressure_min=None,
              viscous_operator="morris")
    kw.update(model_overrides or {})
    model = ws.Model(**kw)
    scene = ws.Scene(dim=2, dx=dx, gravity=(F, 0.0, 0.0), model=model, name="poiseuille_2d")
    Lx = length_cells * dx
    scene.add_fluid_box((0.0, 0.0), (Lx, L))
    scene.set_periodic(x=True)
    scene.add_wall_box((0.0, 0.0), (Lx, L), slip="no-slip", faces=["-y", "+y"])
    scene.set_domain((0.0, -0.5 * L - 5 * dx), (Lx, 1.5 * L + 5 * dx))
    scene.info = {"L": L, "nu": nu, "F": F, "u_max": umax}

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        y = snap["x"][f][:, 1].astype(np.float64)
        u = snap["v"][f][:, 0].astype(np.float64)
        t = float(snap["time"])
        ex = poiseuille_velocity(y, t, F, nu, L)
        centre = np.abs(y - 0.5 * L) < 0.75 * dx
        return {
            "centreline_velocity": float(u[centre].mean()),
            "centreline_exact": float(poiseuille_velocity(np.array([0.5 * L]), t, F, nu, L)[0]),
            "max_error_over_umax": float(np.max(np.abs(u - ex)) / umax),
            "mean_error_over_umax": float(np.mean(np.abs(u - ex)) / umax),
        }

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
