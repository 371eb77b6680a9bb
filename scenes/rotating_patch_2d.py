"""Rotating square patch (Colagrossi; spec §10.4): the tensile-instability test. resolution = particles per side."""
import math

import numpy as np

import warp_sph as ws
from warp_sph.analysis import angular_momentum_z, distance_to_set, nearest_neighbour_distance
from warp_sph.reference import rotating_patch_pressure

DESCRIPTION = "2D rotating square patch L = 1 m, omega = 1 rad/s, free surface; resolution = particles per side"
DEFAULT_RESOLUTION = 50
T_END = 6.0
OUTPUT_EVERY = 0.5


def build(resolution=None, model_overrides=None, L=1.0, omega=1.0, rho0=1000.0):
    n = int(resolution or DEFAULT_RESOLUTION)
    dx = L / n
    umax = omega * L / math.sqrt(2.0)
    kw = dict(rho0=rho0, c0=10.0 * umax, mu=0.0, C_S=0.0, U_max=umax)
    kw.update(model_overrides or {})
    model = ws.Model(**kw)
    scene = ws.Scene(dim=2, dx=dx, model=model, name="rotating_patch_2d")
    c = np.array([0.5 * L, 0.5 * L, 0.0])
    scene.add_fluid_box(
        (0.0, 0.0), (L, L),
        velocity=lambda X: np.stack([omega * (X[:, 1] - c[1]), -omega * (X[:, 0] - c[0]), 0 * X[:, 0]], 1),
        pressure=lambda X: rotating_patch_pressure(X, L, omega, rho0, (0.0, 0.0)),
    )
    # the corners leave nearly ballistically (p = 0 there): by t omega = 6 they are ~0.71 L sqrt(1 + 36) = 4.3 L out
    scene.set_domain((-4.5 * L, -4.5 * L), (5.5 * L, 5.5 * L))
    scene.info = {"L": L, "omega": omega}
    state = {}

    def metrics(snap):
        f = snap["kind"] == 0
        x = snap["x"][f]
        lz = angular_momentum_z(snap)
        state.setdefault("lz0", lz)
        nn = nearest_neighbour_distance(x) / dx
        cls = snap["free_surface"][f]
        lam = snap["lambda"][f]
        # interior: farther than one support radius from every surface / splash particle (the same test for every
        # model variant; the solver's own vicinity flag exists only with the PST)
        surf = (cls == 2) | (cls == 3)
        interior = ~surf & (distance_to_set(x, x[surf]) > snap["h"] * 2.0)
        nn_int = nn[interior]
        ids = snap["id"][f] if "id" in snap else np.arange(len(x))
        if "core_ids" not in state:  # the negative-pressure core: fluid that starts within 0.25 L of the centre
            state["core_ids"] = ids[np.linalg.norm(x - c[:2], axis=1) < 0.25 * L]
        core = np.isin(ids, state["core_ids"])
        return {
            "Lz_ratio": lz / state["lz0"] if state["lz0"] != 0 else float("nan"),
            "min_nn_distance": float(nn.min()),
            "interior_min_nn_distance": float(nn_int.min()) if nn_int.size else float("nan"),
            "p01_nn_distance": float(np.percentile(nn, 1)),
            "surface_particle_ratio": float(np.count_nonzero((cls == 2) | (cls == 3)) / (4.0 * n)),
            "core_surface_fraction": float(np.count_nonzero(core & surf) / max(np.count_nonzero(core), 1)),
            "interior_lambda_min": float(lam[interior].min()) if np.any(interior) else float("nan"),
        }

    scene.metrics = metrics
    scene.metrics_any_order = True
    return scene
