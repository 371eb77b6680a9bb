"""Uniform flow through a 2D channel with an inlet and an outlet only (the open-boundary channel test, docs/open-boundaries.md): free-slip plates
y = 0 and H, inlet buffer upstream of x = 0 at speed U, outlet buffer beyond x = L at p = 0, no gravity, no
periodic axis.  The exact solution is u = (U, 0), p = 0 everywhere; it starts there.  resolution = H / dx."""
import numpy as np

import warp_sph as ws

DESCRIPTION = "2D channel, inlet U = 1 m/s at x = 0, outlet p = 0 at x = 4H, free-slip plates; resolution = H/dx"
DEFAULT_RESOLUTION = 10
T_END = 80.0  # 20 flow-through times L/U
OUTPUT_EVERY = 4.0


def build(resolution=None, model_overrides=None, H=1.0, length=4.0, U=1.0, rho0=1000.0, nu=1.0e-3):
    n = int(resolution or DEFAULT_RESOLUTION)
    dx = H / n
    L = length * H
    kw = dict(rho0=rho0, c0=10.0 * U, mu=rho0 * nu, U_max=U)
    kw.update(model_overrides or {})
    scene = ws.Scene(dim=2, dx=dx, gravity=(0.0, 0.0), model=ws.Model(**kw), name="channel_2d")
    scene.add_fluid_box((0.0, 0.0), (L, H), velocity=(U, 0.0))
    inlet = scene.add_inlet((0.0, 0.0), (0.0, H), "+x", speed=U)
    outlet = scene.add_outlet((L, 0.0), (L, H), "+x", pressure=0.0)
    Lb_in, Lb_out = inlet.length(dx), outlet.length(dx)
    # fluid in the outlet buffer starts as outlet particles
    scene.add_fluid_box((L, 0.0), (L + Lb_out, H), velocity=(U, 0.0))
    scene.add_wall_box((-Lb_in, 0.0), (L + Lb_out, H), slip="free", faces=["-y", "+y"])
    R = 2.0 * scene.smoothing_length()
    scene.set_domain((-Lb_in - 2 * R, -2 * R), (L + Lb_out + 2 * R, H + 2 * R))
    scene.capacity = None
    scene.info = {"H": H, "L": L, "U": U, "flow_through_time": L / U}

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        x = snap["x"][f].astype(np.float64)
        u = snap["v"][f].astype(np.float64)
        p = snap["p"][f].astype(np.float64)
        mid = (x[:, 0] > 0.25 * L) & (x[:, 0] < 0.75 * L)  # away from the ends
        return {
            "n_fluid": int(f.sum()),
            "mean_u_over_U": float(u[mid, 0].mean() / U),
            "max_u_error_over_U": float(np.max(np.abs(u[mid, 0] - U)) / U),
            "max_v_over_U": float(np.max(np.abs(u[mid, 1])) / U),
            "p_rms_over_rhoU2": float(np.sqrt(np.mean(p[mid] ** 2)) / (rho0 * U * U)),
            "fluid_mass": float(snap["mass"][f].astype(np.float64).sum()),
        }

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
