"""Rayleigh-Taylor instability (docs/validation.md#rayleigh-taylor; Grenier et al. 2009 set-up): box L x 2L with
no-slip walls, heavy fluid (rho 1.8) over light (rho 1.0), interface y = L - a0 sin(2 pi x / L), g = 1,
Re = sqrt(g L^3)/nu = 420 by default (PySPH's definition, V = sqrt(0.5 L_y g), gives nu twice as large:
re_definition="pysph").
resolution = L/dx.  a0 = 0.15 L is the nonlinear case; a0 = 0.005 L the linear-growth test."""
import math

import numpy as np

import warp_sph as ws

DESCRIPTION = "2D Rayleigh-Taylor, heavy 1.8 over light 1.0, box 1 x 2, g = 1, Re 420; resolution = L/dx"
DEFAULT_RESOLUTION = 50
T_END = 5.0
OUTPUT_EVERY = 0.25


def build(resolution=None, model_overrides=None, L=1.0, g=1.0, a0=0.15, Re=420.0, re_definition="grenier",
          rho_heavy=1.8, rho_light=1.0, mode="sin", seed_velocity=False, conform=False, walls="no-slip",
          pressure_datum="top"):
    """mode "sin" (the interface above) or "cos" (the wall-compatible single mode for the linear-growth test);
    seed_velocity: start with the linear eigenmode's potential-flow velocity (amplitude a0 sigma), so the fit of the
    growth rate needs no start-up transient; conform: move the lattice by the eigenmode's divergence-free
    displacement (the same field as the velocity, amplitude a0) and split the phases between the two lattice rows
    at y = L, so that the interface follows the mode exactly instead of a staircase of whole particles (below
    a0 ~ dx the staircase does not carry the mode).  walls: "no-slip" or "free-slip" box, or "periodic" sides (the
    unbounded problem of the linear theory) with free-slip walls at the bottom and top.
    pressure_datum: where the gauge pressure is 0 - "top" (the top wall; p >= 0 everywhere) or "interface" (the
    undisturbed interface y = L; the heavy fluid above it is in tension).  The closed box leaves the level free, but
    the SPH pressure sum p_j + |p_i| does not: its zeroth-order error p_i sum_j grad W_ij V_j gives the particle
    lattice a shear stiffness proportional to the pressure, which holds back the interface mode (measured, L/40,
    periodic sides: sigma/theory 0.39 / 0.74 / 1.00 for p at the interface 3.8 / 1.8 / 0,
    docs/decisions/015-rayleigh-taylor-pressure-datum.md).
    Use "interface" with periodic sides: clamped to p >= 0 at the walls, a wall under tension does not hold the fluid."""
    if mode not in ("sin", "cos"):
        raise ws.ConfigError(f"mode must be 'sin' or 'cos', got {mode!r}")
    if conform and mode != "cos":
        raise ws.ConfigError("conform=True needs mode='cos' (the sin mode's displacement would move particles "
                             "through the side walls)")
    if walls not in ("no-slip", "free-slip", "periodic"):
        raise ws.ConfigError(f"walls must be 'no-slip', 'free-slip' or 'periodic', got {walls!r}")
    if pressure_datum not in ("top", "interface"):
        raise ws.ConfigError(f"pressure_datum must be 'top' or 'interface', got {pressure_datum!r}")
    if re_definition not in ("grenier", "pysph"):
        raise ws.ConfigError(f"re_definition must be 'grenier' or 'pysph', got {re_definition!r}")
    if not abs(a0) < L:
        raise ws.ConfigError(f"a0 = {a0!r} must satisfy |a0| < L = {L!r}: the interface y = L - a0 sin(2 pi x / L) "
                             "would cross the bottom or the top wall")
    res = int(resolution or DEFAULT_RESOLUTION)
    dx = L / res
    nu = math.sqrt(g * L**3) / Re if re_definition == "grenier" else math.sqrt(0.5 * 2 * L * g) * 2 * L / Re
    c0 = 10.0 * math.sqrt(g * 2.0 * L)
    kw = dict(rho0=rho_heavy, c0=c0, gamma=7.0, mu=rho_heavy * nu, U_max=math.sqrt(g * L), free_surface=False,
              wall_pressure_min=None,
              phases=(ws.Phase(name="light", rho0=rho_light, c0=c0, gamma=7.0, mu=rho_light * nu),))
    kw.update(model_overrides or {})
    model = ws.Model(**kw)
    k = 2.0 * math.pi / L
    shape = np.sin if mode == "sin" else np.cos
    eta = lambda x: L - a0 * shape(k * x)  # noqa: E731  interface height

    p_shift = 0.0 if pressure_datum == "top" else -rho_heavy * g * L

    def pressure(X):
        e = eta(X[:, 0])
        heavy = X[:, 1] >= e
        return p_shift + np.where(heavy, rho_heavy * g * (2 * L - X[:, 1]),
                                  rho_heavy * g * (2 * L - e) + rho_light * g * (e - X[:, 1]))

    scene = ws.Scene(dim=2, dx=dx, gravity=(0.0, -g, 0.0), model=model, name="rayleigh_taylor_2d")
    pts = ws.lattice_box(np.array([0.0, 0.0, 0.0]), np.array([L, 2 * L, 0.0]), dx, 2)
    A = (rho_heavy - rho_light) / (rho_heavy + rho_light)
    sigma = math.sqrt(A * g * k + nu**2 * k**4) - nu * k**2  # equal-nu viscous approximation
    dshape = (lambda z: np.cos(z)) if mode == "sin" else (lambda z: -np.sin(z))

    def eigen_displacement(X):  # the mode's potential-flow displacement: eta - L at the interface, div = 0
        e = np.exp(-k * np.abs(X[:, 1] - L))
        s_ = np.sign(X[:, 1] - L)
        return np.stack([s_ * a0 * dshape(k * X[:, 0]) * e, -a0 * shape(k * X[:, 0]) * e, 0 * e], 1)

    if conform:
        phase = np.where(pts[:, 1] >= L, 0, 1).astype(np.int32)
        pts = pts + eigen_displacement(pts)
    else:
        phase = np.where(pts[:, 1] >= eta(pts[:, 0]), 0, 1).astype(np.int32)
    vel = None
    if seed_velocity:
        def vel(X):  # d(eta - L)/dt = sigma (eta - L) at the interface, decaying as exp(-k |y - L|)
            return sigma * eigen_displacement(X)
    scene.add_fluid_particles(pts, pressure=pressure, phase=phase, velocity=vel)
    m = 6 * dx + 4 * model.smoothing_length(2, dx)
    if walls == "periodic":  # side boundaries periodic (the unbounded problem of the theory), walls top and bottom
        scene.set_periodic(x=True)
        scene.add_wall_box((0.0, 0.0), (L, 2 * L), slip="free", faces=["-y", "+y"])
        scene.set_domain((0.0, -m), (L, 2 * L + m))
    else:
        scene.add_wall_box((0.0, 0.0), (L, 2 * L), slip="no-slip" if walls == "no-slip" else "free", faces="all")
        scene.set_domain((-m, -m), (L + m, 2 * L + m))
    scene.info = {"L": L, "g": g, "a0": a0, "nu": nu, "atwood": A, "k": k, "sigma_theory": sigma,
                  "sigma_inviscid": math.sqrt(A * g * k), "time_unit": math.sqrt(L / g)}

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        x, v, m_ = snap["x"][f], snap["v"][f], snap["mass"][f]
        band = np.abs(x[:, 1] - L) < 0.5 * L
        # amplitude of the single mode in the vertical momentum near the interface: grows as exp(sigma t) while
        # the motion is linear, independent of where the particles sit on the lattice
        amp = float(np.sum(m_[band] * v[band, 1] * shape(k * x[band, 0])) / np.sum(m_[band]))
        heavy = snap["phase"][f] == 0
        return {"vy_mode": amp,
                "heavy_min_y": float(x[heavy, 1].min()), "light_max_y": float(x[~heavy, 1].max())}

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
