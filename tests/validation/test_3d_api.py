"""3D physics through the public API (ws.Scene in 3D, Wendland C2 with h = 1.5 dx, walls built by add_wall_box,
periodic axes), against analytic solutions, at resolutions the CPU CI runs in seconds:

- plane Poiseuille between no-slip plates (periodic x and y, body force along x): the steady profile
  u(z) = g z (H - z) / (2 nu); with free-slip plates the same check must fail;
- a hydrostatic tank at rest: the pressure of each lattice layer against rho g (H - z).
"""
import numpy as np

import warp_sph as ws
from warp_sph import Kind


def _poiseuille_3d(device, slip, n=10, H=0.1, nu=0.01, g=0.08):
    """Plates at z = 0 and z = H, n particles across; to t = 1.5 H^2/nu (the slowest mode decays by e^-15)."""
    dx = H / n
    U = g * H * H / (8.0 * nu)
    model = ws.Model(rho0=1000.0, c0=10.0 * U, mu=1000.0 * nu, free_surface=False, U_max=U, h_factor=1.5)
    scene = ws.Scene(3, dx, gravity=(g, 0.0, 0.0), model=model, name="poiseuille_3d_api")
    L = 6 * dx  # periodic lengths: twice the kernel support (3 dx)
    scene.add_fluid_box((0.0, 0.0, 0.0), (L, L, H))
    scene.add_wall_box((0.0, 0.0, 0.0), (L, L, H), faces=["-z", "+z"], slip=slip)
    scene.set_periodic(x=True, y=True)
    scene.set_domain((0.0, 0.0, -4 * dx), (L, L, H + 4 * dx))
    sim = ws.Simulation(scene, device=device, quiet=True)
    sim.run(t_end=1.5 * H * H / nu)
    snap = sim.snapshot()
    f = snap["kind"] == Kind.FLUID
    z, v = snap["x"][f, 2], snap["v"][f]
    exact = g / (2.0 * nu) * z * (H - z)
    return float(np.max(np.abs(v[:, 0] - exact)) / U), float(np.max(np.abs(v[:, 1:])) / U)


def test_poiseuille_3d_no_slip_plates(device):
    # measured (CPU, 2026-12-18; docs/validation.md#cases): max |u - u_exact| 1.6% of u_max, cross-flow 0.13% (free-slip
    # plates: 11.8 u_max)
    err, cross = _poiseuille_3d(device, "no-slip")
    assert err < 0.03, f"max |u - u_exact| / u_max = {err:.4f} (need < 0.03)"
    assert cross < 0.01, f"max |v, w| / u_max = {cross:.4f} (need < 0.01)"


def test_poiseuille_3d_check_fails_with_free_slip_plates(device):
    # free-slip plates hold no shear: the fluid accelerates as a plug and the profile check must miss by far
    err, _ = _poiseuille_3d(device, "free")
    assert err > 0.5, f"free-slip plates gave max |u - u_exact| / u_max = {err:.4f}: the check cannot tell them apart"


def test_hydrostatic_tank_3d_layer_pressures(device):
    H, n = 0.1, 8
    dx = H / n
    g = 9.81
    scene = ws.Scene(3, dx, gravity=(0.0, 0.0, -g), model=ws.Model(rho0=1000.0, c0=10.0 * np.sqrt(g * H)),
                     name="tank_3d_api")
    scene.add_fluid_box((0.0, 0.0, 0.0), (H, H, H), pressure="hydrostatic")
    scene.add_wall_box((0.0, 0.0, 0.0), (H, H, 1.5 * H))
    sim = ws.Simulation(scene, device=device, quiet=True)
    sim.run(t_end=0.3)  # ~30 acoustic crossings of the column
    snap = sim.snapshot()
    f = snap["kind"] == Kind.FLUID
    z, p = snap["x"][f, 2], snap["p"][f]
    layer = np.floor(z / dx).astype(int)
    errs = []
    for k in range(n - 1):  # every layer but the free-surface one (its kernel support is cut)
        sel = layer == k
        zk = float(z[sel].mean())
        errs.append(abs(float(p[sel].mean()) - 1000.0 * g * (H - zk)) / (1000.0 * g * H))
    # measured (CPU, 2026-12-18, n = 8, t = 0.3 s; docs/validation.md#cases): largest layer error 1.07% of rho g H, max
    # speed 0.0175 sqrt(gH) (the WCSPH residual of a tank at rest). Released from p = 0 instead, the column is still
    # ringing at t = 0.3 s: layer errors up to 30% of rho g H, so the pressure check fails.
    assert max(errs) < 0.03, f"layer pressure errors / (rho g H): {np.round(errs, 4).tolist()} (need < 0.03)"
    speed = float(np.max(np.linalg.norm(snap["v"][f], axis=1)))
    assert speed < 0.05 * np.sqrt(g * H), f"max speed {speed:.3g} m/s in a tank at rest"
