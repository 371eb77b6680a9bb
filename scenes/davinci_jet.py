"""The Da Vinci jet (Colagrossi et al. 2021; docs/open-boundaries.md#davinci-jet): a square water jet H_J = 0.4 m
leaving a sluice at U = 1.5 m/s falls H_fall = 0.70 m onto a pool of depth H_P = 2.7 H_J and plan 10 H_J x 8 H_J.
Frame: x streamwise, y lateral, z up; back wall at x = 0 and bottom at z = 0 (free-slip dummy particles); the inlet
is a vertical plane in the back wall above the pool, the flow +x; outlets with hydrostatic pressure rho_w g (H_P - z)
on the front (x = L_x) and lateral (y = 0, y = L_y) sides; open top.  phases = 1: sluice-gate boundary-layer
profile U min(1, (zeta/delta)^(1/7)), delta = 0.25 H_J, rescaled to mean U.  phases = 2: uniform U, 20% of the
jet's lattice sites air (seeded), an air frame 0.25 H_J thick around the water section (seed Fig. 6).
resolution = H_J / dx (paper: 60).

metrics(snap), per output (summary.json), besides the pool level and the open boundaries' mass flow (scenes/
jet_metrics.py for the definitions):
    jet_lowest_z, jet_penetration_depth [m]   the lowest jet water (entered through the inlet, by obid) in the pool
                                              plan, and H_P - that height (< 0 before the jet reaches the pool)
    pool_kinetic_energy [J], ke_fraction_shear_layers   over the water in the pool plan below H_P: the share of its
                                              kinetic energy in particles with |omega| > omega_ref = U_impact / H_J
    q_volume [m^3]                            sum m / rho over the fluid with Q > 200 1/s^2 (the seed's iso-value)
    mass_imbalance                            (m(t) - m(0) - (m_in - m_out)) / m(0), m the fluid mass; m(0) from
                                              the output at t = 0, or for a restarted run m - (m_in - m_out) at its
                                              first output (mass_imbalance_since gives that time)
    mass_imbalance_by_phase                   phases = 2: the same per phase (the open boundaries' per-phase sums
                                              mass_*_by_phase), each over the m(0) of all fluid
    air_particles, air_below_surface, air_volume_fraction_below_surface   phases = 2"""
import math

import numpy as np

import warp_sph as ws

from . import jet_metrics as jm

DESCRIPTION = "3D Da Vinci jet into a pool (seed paper), phases=1|2; resolution = H_J/dx (paper 60)"
DEFAULT_RESOLUTION = 10
T_END = 10.4
OUTPUT_EVERY = 0.1
SCENE_FIRST = ("phases", "c0", "U_max")  # `--set phases=2` is this scene's option, not Model.phases


def sluice_profile(zeta, H_J, U, delta_frac=0.25):
    """U_in(zeta) = U' min(1, (zeta/delta)^(1/7)) with zeta the distance from the section's lower edge, U' such that
    the mean over the section is U."""
    delta = delta_frac * H_J
    shape = lambda z: np.minimum(1.0, np.maximum(z, 0.0) / delta) ** (1.0 / 7.0)  # noqa: E731
    zz = (np.arange(2000) + 0.5) / 2000 * H_J
    return U * shape(zeta) / shape(zz).mean()


def build(resolution=None, model_overrides=None, phases=1, H_J=0.4, U=1.5, depth_ratio=2.7, fall_height=0.70,
          pool_length=10.0, pool_width=8.0, air_fraction=0.2, frame=0.25, seed=1, c0=50.0, U_max=4.0,
          epsilon=0.05, capacity_factor=1.3):
    if phases not in (1, 2):
        raise ws.ConfigError(f"davinci_jet phases must be 1 or 2, got {phases!r}")
    res = resolution or DEFAULT_RESOLUTION
    dx = H_J / res
    g = 9.81
    H_P = math.floor(depth_ratio * H_J / dx + 1e-6) * dx  # the pool fills whole lattice layers; the outlets hold it
    Lx, Ly = pool_length * H_J, pool_width * H_J
    # acoustic Courant 1.5 (docs/decisions/011-acoustic-courant-1.5-for-the-jet.md; the seed's dt implies 1.3-1.5):
    # the jet-impact proxy (benchmarks/studies/nu_delta_jet_proxy.py), the 2D dam break and the hydrostatic tank to
    # t sqrt(g/H) = 100 gave the same results at 1.5 as at 1.0
    # the paper's delta-LES-SPH, kept here to reproduce it (decision 020: the product default is C_S = 0, h = 2 dx):
    # Smagorinsky C_S = 0.18 with l = R = 3 dx (h = 1.5 dx), C_delta = 6
    kw = dict(c0=c0, U_max=U_max, C_delta=6.0, C_S=0.18, h_factor=1.5, mu=1.0e-3, cfl_acoustic=1.5)
    if phases == 2:
        kw.update(phases=(ws.Phase(name="air", rho0=1.2, gamma=1.4, mu=1.8e-5),), interface_epsilon=epsilon)
    kw.update(model_overrides or {})
    model = ws.Model(**kw)
    scene = ws.Scene(dim=3, dx=dx, gravity=(0.0, 0.0, -g), model=model, name="davinci_jet")
    R = 2.0 * scene.smoothing_length()
    # jet section in the plane x = 0: centred in y, its centre fall_height above the pool surface
    zc = H_P + fall_height
    y0, y1 = 0.5 * Ly - 0.5 * H_J, 0.5 * Ly + 0.5 * H_J
    z0, z1 = zc - 0.5 * H_J, zc + 0.5 * H_J
    if phases == 1:
        inlet = scene.add_inlet((0.0, y0, z0), (0.0, y1, z1), "+x",
                                speed=lambda X: sluice_profile(X[:, 2] - z0, H_J, U), phase=0, seed=seed)
    else:
        fr = frame * H_J
        inlet = scene.add_inlet((0.0, y0 - fr, z0 - fr), (0.0, y1 + fr, z1 + fr), "+x", speed=U, phase=0,
                                frame_phase=1, air_phase=1, air_fraction=air_fraction, core_lo=(0.0, y0, z0),
                                core_hi=(0.0, y1, z1), seed=seed)
    Lb = (int(math.ceil(R / dx - 1e-9)) + 2) * dx
    top = zc + 0.5 * H_J + 2.0 * H_J + 1.0  # domain top: room for the splash
    # outlets: the front (x = L_x) and the two lateral sides, hydrostatic below the nominal level H_P
    # (docs/open-boundaries.md#outlet)
    scene.add_outlet((Lx, -Lb, 0.0), (Lx, Ly + Lb, top), "+x", level=H_P)
    scene.add_outlet((0.0, 0.0, 0.0), (Lx, 0.0, top), "-y", level=H_P)
    scene.add_outlet((0.0, Ly, 0.0), (Lx, Ly, top), "+y", level=H_P)
    # the pool at rest with hydrostatic density, the outlet buffers included (they start as outlet particles)
    scene.add_fluid_box((0.0, -Lb, 0.0), (Lx + Lb, Ly + Lb, H_P), pressure="hydrostatic", phase=0)
    # bottom and back wall (free slip); the back wall stops one support below the inlet section
    wall_top = (z0 - (frame * H_J if phases == 2 else 0.0)) - R
    scene.add_wall_box((0.0, -Lb, 0.0), (Lx + Lb, Ly + Lb, wall_top), slip="free", faces=["-x", "-z"])
    m = 2.0 * R
    scene.set_domain((-inlet.length(dx) - m, -Lb - m, -R - m), (Lx + Lb + m, Ly + Lb + m, top))
    n_pool = (Lx + Lb) * (Ly + 2 * Lb) * H_P / dx**3
    scene.capacity = int(capacity_factor * n_pool) + 10_000
    U_impact = math.sqrt(U * U + 2.0 * g * fall_height)
    scene.info = {"H_J": H_J, "U": U, "H_P": H_P, "H_P_nominal": depth_ratio * H_J, "fall_height": fall_height, "pool": [Lx, Ly], "phases": phases,
                  "Froude": U / math.sqrt(g * H_J), "Reynolds": model.rho0 * U * H_J / model.mu,
                  "impact_speed": U_impact, "inflow_rate_m3_s": U * H_J * H_J,
                  "inflow_rate_kg_s_water": model.rho0 * U * H_J * H_J * (1.0 - (air_fraction if phases == 2 else 0))}
    prev = {}
    omega_ref = U_impact / H_J  # [1/s] the shear layers' threshold of |omega|
    inlet_fallback = [i for i, ob in enumerate(scene._open) if ob.kind == "inlet"]
    scene.info.update(omega_ref=omega_ref, q_threshold=jm.Q_THRESHOLD)

    def metrics(snap):
        f = snap["kind"] == ws.Kind.FLUID
        x = snap["x"][f].astype(np.float64)
        v = snap["v"][f].astype(np.float64)
        m_ = snap["mass"][f].astype(np.float64)
        ph = snap["phase"][f]
        water = ph == 0
        t = float(snap["time"])
        pool = water & (x[:, 0] >= 0) & (x[:, 0] <= Lx) & (x[:, 1] >= 0) & (x[:, 1] <= Ly)
        # pool level: the top water particle of each dx column in the quiet back-lateral strips, median
        quiet = pool & (x[:, 0] > 0.6 * Lx) & (x[:, 0] < 0.9 * Lx)
        level = float("nan")
        if quiet.any():
            cols = np.floor(x[quiet, 0] / dx).astype(np.int64) * 100000 + np.floor(x[quiet, 1] / dx).astype(np.int64)
            order = np.lexsort((x[quiet, 2], cols))
            c_sorted = cols[order]
            last = np.r_[c_sorted[1:] != c_sorted[:-1], True]
            level = float(np.median(x[quiet, 2][order][last]) + 0.5 * dx)
        m_in = float(snap.get("mass_in_total", 0.0))
        m_out = float(snap.get("mass_out_total", 0.0)) - float(snap.get("mass_back_total", 0.0))
        dt_ = t - prev.get("t", 0.0)
        rate_in = (m_in - prev.get("m_in", 0.0)) / dt_ if dt_ > 0 else 0.0
        rate_out = (m_out - prev.get("m_out", 0.0)) / dt_ if dt_ > 0 else 0.0
        prev.update(t=t, m_in=m_in, m_out=m_out)
        out = {"n_fluid": int(f.sum()), "fluid_mass": float(m_.sum()), "pool_mass": float(m_[pool].sum()),
               "pool_level": level, "pool_level_drift": level - H_P,  # H_P: the pool as built (whole layers)
               "max_speed": float(np.sqrt((v * v).sum(1)).max()),
               "mass_in_total": m_in, "mass_out_total": m_out, "inflow_rate": rate_in, "outflow_rate": rate_out}
        out.update(jet_measures(snap, f, x, v, m_, pool, t, m_in, m_out))
        if phases == 2:
            out["mass_imbalance_by_phase"] = phase_imbalance(snap, m_, ph, t)
            air = ph == 1
            below = air & (x[:, 2] < level - 2 * dx) & (x[:, 0] >= 0) & (x[:, 0] <= Lx)
            out["air_particles"] = int(air.sum())
            out["air_below_surface"] = int(below.sum())
            out["air_volume_fraction_below_surface"] = float(below.sum() / max(1, (pool & (x[:, 2] < level)).sum()))
        return out

    def phase_imbalance(snap, m_, ph, t):
        """(m_chi(t) - m_chi(0) - (in_chi - out_chi + back_chi)) / m(0) per phase (m(0): all fluid at the first output)"""
        flux = [np.asarray(snap.get(f"mass_{k}_by_phase", np.zeros(phases)), np.float64) for k in ("in", "out", "back")]
        net = flux[0] - flux[1] + flux[2]
        m_ph = np.array([m_[ph == c].sum() for c in range(phases)])
        if "m0_ph" not in prev:
            prev["m0_ph"] = m_ph - net
        return ((m_ph - prev["m0_ph"] - net) / max(float(prev["m0_ph"].sum()), 1e-300)).tolist()

    def jet_measures(snap, f, x, v, m_, in_plan, t, m_in, m_out):
        jet = jm.jet_water(snap, jm.inlet_indices(snap, inlet_fallback))[f]
        z_jet = x[jet & in_plan, 2]
        below = in_plan & (x[:, 2] < H_P)
        om = np.linalg.norm(np.asarray(snap["vorticity"], np.float64)[f], axis=1) if "vorticity" in snap else None
        ke = 0.5 * m_[below] * (v[below] ** 2).sum(1)
        out = {"jet_lowest_z": float(z_jet.min()) if len(z_jet) else float("nan"),
               "jet_penetration_depth": jm.penetration_depth(z_jet, H_P),
               "pool_kinetic_energy": float(ke.sum()),
               "ke_fraction_shear_layers": (jm.ke_fraction(m_[below], v[below], om[below], omega_ref)
                                            if om is not None else float("nan")),
               "q_volume": (jm.q_volume(m_, np.asarray(snap["rho"])[f], np.asarray(snap["Q"])[f])
                            if "Q" in snap else float("nan"))}
        if "m0" not in prev:
            prev["m0"] = float(m_.sum()) - (m_in - m_out)
            prev["m0_t"] = t
        out["mass_imbalance"] = jm.mass_imbalance(float(m_.sum()), prev["m0"], m_in, m_out)
        out["mass_imbalance_since"] = prev["m0_t"]
        return out

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
