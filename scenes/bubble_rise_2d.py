"""Air bubble rising in a closed water column (docs/validation.md#reported), no surface
tension.

Set-up (ours; the 6R x 10R tank of the bubble tests of Grenier et al. 2009 / Hammani et al. 2020, without their surface
tension): a circular air bubble of radius R_b centred 2.5 R_b above the bottom, mid-width, of a closed 6 R_b x 10 R_b
tank full of water, free-slip walls, g = 9.81.  Water 1000 kg/m^3, air 1.2 kg/m^3 (ratio 833), mu_w = 1e-3 Pa s.
resolution = R_b/dx.

Reference for the rise velocity (ours, stated in the scene info): potential flow round a 2D circular cylinder has an
added mass equal to the displaced mass, so the bubble starts with the acceleration g (rho_w - rho_a)/(rho_w + rho_a)
~ g, and the centroid follows y_c(t) - y_c(0) = a t^2/2 while the bubble is still round (t sqrt(g/R_b) < ~1).  The later
rise (a cap bubble, no surface tension) is reported, not checked: the Davies-Taylor-type 2D estimate is
U ~ 0.5 sqrt(g R_cap) for a planar cap of front radius R_cap.

Connectivity metrics: the air particles form a graph with an edge for every air-air pair closer than the kernel support
R = 2h; the bubble is "one connected air region" when that graph has a single component.  Inter-penetration: air
particles whose nearest neighbour of any phase is water within 0.75 dx, and water particles inside the bubble's
convex region (closer to the air centroid than 0.5 of the bubble's equivalent radius)."""
import math

import numpy as np

import warp_sph as ws

DESCRIPTION = "2D air bubble (radius R_b) rising in a closed 6 R_b x 10 R_b water tank, no surface tension; resolution = R_b/dx"
DEFAULT_RESOLUTION = 10
T_END = 3.0 * math.sqrt(0.1 / 9.81)
OUTPUT_EVERY = T_END / 12


def air_components(xa, link):
    """Number of connected components of the points xa (N, 2+) with an edge for pairs closer than link, and the size
    of the largest one (union-find over a dense distance matrix: the bubble has at most a few thousand particles)."""
    n = len(xa)
    if n == 0:
        return 0, 0
    parent = np.arange(n)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    d2 = np.sum((xa[:, None, :2] - xa[None, :, :2]) ** 2, axis=-1)
    ii, jj = np.nonzero(np.triu(d2 < link * link, 1))
    for a, b in zip(ii, jj, strict=True):
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
    roots = np.array([find(a) for a in range(n)])
    _, counts = np.unique(roots, return_counts=True)
    return int(len(counts)), int(counts.max())


def build(resolution=None, model_overrides=None, radius=0.1, g=9.81, width=6.0, height=10.0, centre_height=2.5):
    res = resolution or DEFAULT_RESOLUTION
    if not isinstance(res, (int, float)) or res < 4:
        raise ws.ConfigError(f"resolution (R_b/dx) must be >= 4, got {res!r}")
    Rb = float(radius)
    if not Rb > 0:
        raise ws.ConfigError(f"radius must be > 0 m, got {radius!r}")
    if not 1.0 < centre_height < height - 1.0:
        raise ws.ConfigError(f"centre_height = {centre_height!r} (in bubble radii) must lie between 1 and height - 1 "
                             f"= {height - 1.0:g}: the bubble would be cut by the floor or the lid")
    if not width > 2.0:
        raise ws.ConfigError(f"width = {width!r} (in bubble radii) must exceed 2: the bubble would be cut by the side "
                             "walls")
    dx = Rb / res
    W, Ht, yc = width * Rb, height * Rb, centre_height * Rb
    xc = 0.5 * W
    c0 = 10.0 * math.sqrt(g * Ht)
    # air c0: the physical 343 m/s at R_b = 0.1 m (11 c0_w, scaled with c0_w for other radii).  The default 4.3 c0_w
    # (docs/model.md#sound-speed) would compress the air at 7.5 R_b depth to 1.32 rho_a (p = rho_w g 7.5 R_b,
    # gamma = 1.4), outside the density bounds; 11 c0_w gives 1.05
    kw = dict(c0=c0, U_max=math.sqrt(g * 2 * Rb), mu=1.0e-3, free_surface=False,
              phases=(ws.Phase(name="air", rho0=1.2, c0=11.0 * c0, gamma=1.4, mu=1.8e-5),))
    kw.update(model_overrides or {})
    model = ws.Model(**kw)
    rho_w, rho_a = model.rho0, model.phases[0].rho0
    pts = ws.lattice_box(np.array([0.0, 0.0, 0.0]), np.array([W, Ht, 0.0]), dx, 2)
    air = (pts[:, 0] - xc) ** 2 + (pts[:, 1] - yc) ** 2 < Rb * Rb
    phase = air.astype(np.int32)

    def pressure(X):  # water hydrostatic from p = 0 at the lid; the air continues the water pressure at its centre
        pw = rho_w * g * (Ht - X[:, 1])
        pa = rho_w * g * (Ht - yc) + rho_a * g * (yc - X[:, 1])
        inside = (X[:, 0] - xc) ** 2 + (X[:, 1] - yc) ** 2 < Rb * Rb
        return np.where(inside, pa, pw)

    scene = ws.Scene(dim=2, dx=dx, gravity=(0.0, -g, 0.0), model=model, name="bubble_rise_2d")
    scene.add_fluid_particles(pts, pressure=pressure, phase=phase)
    scene.add_wall_box((0.0, 0.0), (W, Ht), slip="free", faces="all")
    m = 6 * dx + 4 * model.smoothing_length(2, dx)
    scene.set_domain((-m, -m), (W + m, Ht + m))
    accel = g * (rho_w - rho_a) / (rho_w + rho_a)  # potential-flow start (added mass of a cylinder = displaced mass)
    scene.info = {"radius": Rb, "g": g, "width": W, "height": Ht, "centre": [xc, yc], "rho_water": rho_w,
                  "rho_air": rho_a, "time_unit": math.sqrt(Rb / g), "initial_acceleration_theory": accel,
                  "n_air": int(np.count_nonzero(air))}
    link = 2.0 * model.smoothing_length(2, dx)  # the kernel support R

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        x, v, ph = snap["x"][f], snap["v"][f], snap["phase"][f]
        a = ph == 1
        xa = x[a]
        ncomp, largest = air_components(xa, link)
        cen = xa[:, :2].mean(axis=0)
        # inter-penetration: air particles whose nearest neighbour is a water particle closer than 0.75 dx
        xw = x[~a]
        near = (np.abs(xw[:, 0] - cen[0]) < 3 * Rb) & (np.abs(xw[:, 1] - cen[1]) < 3 * Rb)
        d_aw = np.sqrt(np.min(np.sum((xa[:, None, :2] - xw[None, near, :2]) ** 2, -1), axis=1))
        d_aa = np.sum((xa[:, None, :2] - xa[None, :, :2]) ** 2, -1)
        np.fill_diagonal(d_aa, np.inf)
        d_aa = np.sqrt(d_aa.min(axis=1))
        r_eq = math.sqrt(len(xa) * dx * dx / math.pi)
        water_inside = int(np.count_nonzero(np.sum((xw[near, :2] - cen) ** 2, -1) < (0.5 * r_eq) ** 2))
        return {"air_components": ncomp, "air_largest_fraction": largest / max(len(xa), 1),
                "centroid_y": float(cen[1]), "centroid_x": float(cen[0]),
                "rise_velocity": float(v[a, 1].mean()),
                "air_close_to_water": int(np.count_nonzero((d_aw < 0.75 * dx) & (d_aw < d_aa))),
                "water_inside_bubble": water_inside,
                "max_speed_water": float(np.linalg.norm(v[~a], axis=1).max())}

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
