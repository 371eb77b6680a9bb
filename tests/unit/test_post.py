"""Post-processing: vortex diagnostics on analytic fields, iso-surfaces of a particle sphere, XDMF sidecar.

Tolerances: the renormalised gradient (docs/model.md#operators) is exact for a linear velocity field wherever the
support is full (float32 round-off ~1e-5 relative), so interior particles must meet Q within 2% (the acceptance bound).
A wrong norm convention (e.g. ||D|| = sqrt(2 D:D) in Q) changes Q by a factor 2 and fails."""
import math

import numpy as np
import pytest
import warp as wp

wp.init()

import warp_sph as ws  # noqa: E402
from warp_sph.post.diagnostics import particle_diagnostics  # noqa: E402
from warp_sph.post.sampling import ParticleField  # noqa: E402
from warp_sph.render.iso import iso_surfaces  # noqa: E402
from warp_sph.solver import Solver  # noqa: E402

DEV = "cpu"
OMEGA, A = 3.0, 2.0


def lattice_solver(dim, velocity, n=14):
    """A fluid box of n^dim particles (no walls, no gravity) with velocity(x) -> (N, 3); Solver refreshed."""
    dx = 0.01
    L = n * dx
    scene = ws.Scene(dim=dim, dx=dx, gravity=(0.0,) * dim, model=ws.Model(c0=10.0, U_max=1.0))
    scene.add_fluid_box((0.0,) * dim, (L,) * dim)
    scene.set_domain((-0.2,) * dim, (L + 0.2,) * dim)
    pset = scene.build()
    c = np.zeros(3)
    c[:dim] = 0.5 * L
    pset.v = velocity(pset.x - c).astype(np.float32)
    if dim == 2:
        pset.v[:, 2] = 0.0
    dev = wp.get_device(DEV)
    with wp.ScopedDevice(dev):
        solver = Solver(pset, dev)
        solver.refresh()
    R = 2.0 * pset.h
    lo, hi = pset.x[:, :dim].min(axis=0), pset.x[:, :dim].max(axis=0)
    interior = np.all((pset.x[:, :dim] - lo > R) & (hi - pset.x[:, :dim] > R), axis=1)
    assert interior.sum() >= 8
    return solver, interior


def rotation(x):  # solid-body rotation about z: Q = Omega^2
    return np.stack([-OMEGA * x[:, 1], OMEGA * x[:, 0], np.zeros(len(x))], axis=1)


def strain(x):  # pure strain u = (a x, -a y, 0): Q = -a^2
    return np.stack([A * x[:, 0], -A * x[:, 1], np.zeros(len(x))], axis=1)


def shear(x):  # simple shear u = (a y, 0, 0): Q = 0 (||W|| = ||D||)
    return np.stack([A * x[:, 1], np.zeros(len(x)), np.zeros(len(x))], axis=1)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("field,Q_exact,omega_z,normD", [
    (rotation, OMEGA**2, 2.0 * OMEGA, 0.0),
    (strain, -A**2, 0.0, 2.0 * A),  # ||D|| = sqrt(2 D:D) = sqrt(2 * 2 a^2)
    (shear, 0.0, -A, A),
])
def test_q_criterion_analytic(dim, field, Q_exact, omega_z, normD):
    solver, inner = lattice_solver(dim, field)
    d = particle_diagnostics(solver)
    Q = d["Q"].numpy()[inner]
    om = d["omega"].numpy()[inner]
    nD = d["norm_D"].numpy()[inner]
    scale = max(OMEGA, A) ** 2  # Q = 0 case: 2% of the velocity-gradient scale squared
    tol = 0.02 * (abs(Q_exact) if Q_exact != 0 else scale)
    assert np.max(np.abs(Q - Q_exact)) < tol, (Q.min(), Q.max(), Q_exact)
    assert np.max(np.abs(om[:, 2] - omega_z)) < 0.02 * max(OMEGA, A)
    assert np.max(np.abs(om[:, :2])) < 0.02 * max(OMEGA, A)
    assert np.max(np.abs(nD - normD)) < 0.02 * max(OMEGA, A)


def sphere_particles(dx, radius):
    n = int(radius / dx) + 2
    ax = np.arange(-n, n + 1) * dx
    X, Y, Z = np.meshgrid(ax, ax, ax, indexing="ij")
    p = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    return p[np.linalg.norm(p, axis=1) < radius] + 0.3  # off the origin


@pytest.mark.parametrize("spacing,max_nodes", [(1.0, 1 << 24), (0.5, 20000)])  # one block; 8 slabs (welded seams)
def test_marching_cubes_sphere_closed_and_volume(spacing, max_nodes):
    dx = 0.02
    p = sphere_particles(dx, 10 * dx)
    pf = ParticleField(p, dx**3, 1.5 * dx, DEV)  # h = 1.5 dx, the 3D default
    if max_nodes < 1 << 24:
        nx, ny, nz = pf.node_counts(spacing * dx)
        assert nx * ny * nz > 4 * max_nodes  # the chunked path is exercised
    mesh = iso_surfaces(pf, spacing * dx, {"s": ("colour", 0.5)}, max_nodes=max_nodes)["s"]
    assert mesh.n_faces > 1000
    assert mesh.boundary_edge_count() == 0  # every edge shared by exactly two triangles
    vol = mesh.volume()  # positive: triangles face outwards
    assert abs(vol / (len(p) * dx**3) - 1.0) < 0.03, vol / (len(p) * dx**3)
    # the surface lies near the sphere of the particle volume: r = (3 N dx^3 / 4 pi)^(1/3)
    r = np.linalg.norm(mesh.points - 0.3, axis=1)
    r_eq = (3 * len(p) * dx**3 / (4 * math.pi)) ** (1 / 3)
    assert np.all(np.abs(r - r_eq) < 0.5 * dx)


def test_hdf5_snapshot_stores_diagnostics(tmp_path):
    """Simulation.save writes Q, vorticity and the velocity gradient; on solid-body rotation they are analytic."""
    from warp_sph.io.hdf5 import read_snapshot

    dx, n = 0.01, 14
    L = n * dx
    c = 0.5 * L
    scene = ws.Scene(dim=2, dx=dx, gravity=(0.0, 0.0), model=ws.Model(c0=10.0, U_max=1.0))
    scene.add_fluid_box((0.0, 0.0), (L, L), velocity=lambda X: np.stack(
        [-OMEGA * (X[:, 1] - c), OMEGA * (X[:, 0] - c), np.zeros(len(X))], axis=1))
    scene.set_domain((-0.2, -0.2), (L + 0.2, L + 0.2))
    sim = ws.Simulation(scene, device=DEV, quiet=True)
    sim.save(str(tmp_path / "s.h5"))
    snap = read_snapshot(str(tmp_path / "s.h5"))
    G = snap["velocity_gradient"]
    assert G.shape == (len(snap["kind"]), 2, 2)
    np.testing.assert_allclose(G, np.broadcast_to([[0.0, -OMEGA], [OMEGA, 0.0]], G.shape), atol=0.02 * OMEGA)
    np.testing.assert_allclose(snap["Q"], OMEGA**2, rtol=0.02)
    np.testing.assert_allclose(snap["vorticity"][:, 2], 2 * OMEGA, rtol=0.02)


def test_periodic_box_has_no_free_surface_and_spans_one_period():
    """A fully periodic box of fluid (3D Taylor-Green-like) has no free surface: the colour = 1/2 mesh is empty (the
    periodic images fill the kernel sums at the faces) and the sampling grid is the period [domain_lo, + period]."""
    from warp_sph.post.sampling import fluid_field
    from warp_sph.render.iso import snapshot_surfaces

    n, dx = 10, 0.1
    g = (np.arange(n) + 0.5) * dx - 0.5
    X = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3).astype(np.float32)
    N = len(X)
    rho = np.full(N, 1.0)
    snap = {"dim": 3, "dx": dx, "h": 1.5 * dx, "x_full": X, "v": np.zeros((N, 3), np.float32), "mass": rho * dx**3,
            "rho": rho, "kind": np.zeros(N, int), "phase": np.zeros(N, int), "Q": np.zeros(N, np.float32),
            "period": np.array([1.0, 1.0, 1.0]), "domain_lo": np.full(3, -0.5), "domain_hi": np.full(3, 0.5)}
    pf = fluid_field(snap, device=DEV)
    np.testing.assert_allclose(pf.lo, -0.5)
    np.testing.assert_allclose(pf.hi, 0.5)
    surf = snapshot_surfaces(snap, device=DEV)
    assert len(surf["free_surface"].faces) == 0
    # the same particles without periodicity: a closed box-shaped free surface
    closed = snapshot_surfaces({**snap, "period": np.zeros(3)}, device=DEV)["free_surface"]
    assert len(closed.faces) > 100
