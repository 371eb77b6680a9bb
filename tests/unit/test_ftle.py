"""FTLE of the particles' flow map (warp_sph/post/flow_map.py, kernels/ftle.py; Sun et al. 2016 CMAME) against flows whose
FTLE is known in closed form.  No solver: particles on a lattice at t0, moved by the exact flow map to t0 + T, the
two snapshot dicts built directly.

Tolerances.  For an affine flow map X = Phi r + b the renormalised SPH gradient is exact, F_raw = Phi M and
F = F_raw M^-1 = Phi, wherever M is invertible; the error is float32 round-off: positions ~0.1-1 m, separations
~dx = 0.01 m, so X_j - X_i loses ~log10(L/dx) digits, relative error ~1e-6 * stretch.  We require |sigma - exact|
<= 1e-4 |exact| + 1e-5 / |T| on the interior (particles farther than the support radius 2h from the lattice's edge)
and, since the renormalisation makes truncated supports exact as well, <= 1e-3 relative on every particle with
min eig(M) >= 0.1.  Measured (float32, CPU): <= 4e-6 1/s (2e-6 relative) everywhere.  A missing renormalisation
(F = F_raw) fails both: interior error 1.6e-3 (M differs from I by ~1e-3 on the lattice), edge error ~2 1/s (tried);
a wrong 1/2 in ln sqrt fails by a factor 2.
"""
import math
import os

import numpy as np
import pytest
import warp as wp

from warp_sph import Kind

wp.init()

from warp_sph.errors import ConfigError  # noqa: E402
from warp_sph.post.flow_map import flow_map_gradient, ftle_between  # noqa: E402

DX = 0.01


def lattice(dim, n):
    """n^dim lattice sites (cell centres) of spacing DX starting at 0, centred-coordinates helper."""
    g = (np.arange(n) + 0.5) * DX
    grids = np.meshgrid(*([g] * dim), indexing="ij")
    x = np.zeros((n**dim, 3))
    for a in range(dim):
        x[:, a] = grids[a].ravel()
    return x


def snap(x, t, dim, ids=None, kind=None, h_factor=2.0, period=None, lo=None, hi=None):
    n = len(x)
    s = {"x_full": np.asarray(x, np.float32), "x": np.asarray(x[:, :dim], np.float32),
         "mass": np.full(n, 1000.0 * DX**dim, np.float32), "rho": np.full(n, 1000.0),
         "kind": np.zeros(n, np.int32) if kind is None else np.asarray(kind, np.int32),
         "id": np.arange(n, dtype=np.int32) if ids is None else np.asarray(ids, np.int32),
         "time": float(t), "h": h_factor * DX, "dim": dim, "dx": DX}
    if period is not None:
        s["period"], s["domain_lo"], s["domain_hi"] = np.asarray(period), np.asarray(lo), np.asarray(hi)
    return s


def interior_mask(x, dim, R):
    lo, hi = x[:, :dim].min(axis=0), x[:, :dim].max(axis=0)
    return np.all((x[:, :dim] - lo > R) & (hi - x[:, :dim] > R), axis=1)


def saddle_map(x, a, T, dim):
    # u = (a x, -a y[, 0]) about the centre c: X - c = diag(e^{aT}, e^{-aT}[, 1]) (x - c)
    c = np.zeros(3)
    c[:dim] = x[:, :dim].mean(axis=0)
    s = np.array([math.exp(a * T), math.exp(-a * T), 1.0])
    return c + (x - c) * s


def shear_map(x, gamma, T):
    # u = (gamma y, 0[, 0]): X = x + gamma T y
    X = x.copy()
    X[:, 0] += gamma * T * x[:, 1]
    return X


def shear_ftle(gamma, T):
    # C = [[1, gT], [gT, 1 + (gT)^2]]: lambda_max = 1 + s^2/2 + s sqrt(1 + s^2/4), s = gamma T
    s = gamma * T
    lam = 1.0 + 0.5 * s * s + abs(s) * math.sqrt(1.0 + 0.25 * s * s)
    return math.log(math.sqrt(lam)) / abs(T)


def check(sig, exact, T, x, dim, lam_M, label):
    R = 4.0 * DX
    inner = interior_mask(x, dim, R)
    assert inner.sum() >= 8
    tol_in = 1e-4 * abs(exact) + 1e-5 / abs(T)
    err_in = np.max(np.abs(sig[inner] - exact))
    ok = np.isfinite(sig)
    assert ok[inner].all(), f"{label}: interior particle without an FTLE"
    err_all = np.max(np.abs(sig[ok] - exact))
    print(f"{label}: exact {exact:.6g} 1/s, interior max |err| {err_in:.3g} (tol {tol_in:.3g}), "
          f"all {ok.sum()} of {len(sig)} valid, max |err| {err_all:.3g}")
    assert err_in <= tol_in, f"{label}: interior error {err_in} > {tol_in}"
    assert np.all(lam_M[ok] >= 0.1)
    assert err_all <= 1e-3 * abs(exact), f"{label}: edge error {err_all}"
    return err_in, err_all


@pytest.mark.parametrize("dim,n", [(2, 24), (3, 14)])
@pytest.mark.parametrize("T", [0.5, -0.5])
def test_saddle_ftle_equals_strain_rate(dim, n, T):
    # steady saddle u = (a x, -a y[, 0]): sigma = a forward (stretching along x) and backward (along y)
    a = 2.0
    x = lattice(dim, n)
    X = saddle_map(x, a, T, dim)
    out = flow_map_gradient(snap(x, 1.0, dim), snap(X, 1.0 + T, dim))
    assert out["window"] == pytest.approx(T)
    check(out["sigma"], a, T, x, dim, out["lam_M"], f"saddle {dim}D T={T}")
    # the flow-map gradient itself, interior: diag(e^{aT}, e^{-aT}[, 1])
    inner = interior_mask(x, dim, 4.0 * DX)
    F_exact = np.diag([math.exp(a * T), math.exp(-a * T), 1.0])[:dim, :dim]
    assert np.max(np.abs(out["F"][inner][:, :dim, :dim] - F_exact)) < 1e-4 * math.exp(abs(a * T))


@pytest.mark.parametrize("dim,n", [(2, 24), (3, 14)])
@pytest.mark.parametrize("gamma,T", [(1.0, 2.0), (3.0, 0.5), (2.0, -1.5)])
def test_simple_shear_ftle_exact(dim, n, gamma, T):
    # u = (gamma y, 0[, 0]): C = [[1, gT], [gT, 1 + g^2 T^2]] (the z row/column identity in 3D)
    x = lattice(dim, n)
    out = flow_map_gradient(snap(x, 0.0, dim), snap(shear_map(x, gamma, T), T, dim))
    check(out["sigma"], shear_ftle(gamma, T), T, x, dim, out["lam_M"], f"shear {dim}D g={gamma} T={T}")


def test_particles_matched_by_id_and_missing_ones_nan():
    # snap1 lists the particles in reverse order, one is gone (deleted at an outlet), one new (spawned at an inlet),
    # and snap0 has a wall particle: sigma still exact where defined, NaN for the gone one and the wall
    dim, a, T = 2, 1.5, 0.4
    x = lattice(dim, 20)
    n = len(x)
    kind0 = np.zeros(n, np.int32)
    kind0[5] = 1  # a wall particle at t0: no FTLE (and not a neighbour)
    X = saddle_map(x, a, T, dim)
    gone = 137
    keep = np.array([i for i in range(n) if i != gone])[::-1]
    X1 = np.concatenate([X[keep], [[9.0, 9.0, 0.0]]])
    ids1 = np.concatenate([keep, [n + 7]])
    kind1 = np.zeros(len(X1), np.int32)
    kind1[0] = 4  # an outlet particle at t1 still carries its position: matched
    sig = ftle_between(snap(x, 0.0, dim, kind=kind0), snap(X1, T, dim, ids=ids1, kind=kind1))
    assert sig.shape == (n,)
    assert np.isnan(sig[gone]) and np.isnan(sig[5])
    assert np.isfinite(sig[keep[0]])
    ok = np.isfinite(sig)
    assert ok.sum() == n - 2
    assert np.max(np.abs(sig[ok] - a)) <= 1e-3 * a


def test_periodic_shear_unwrapped():
    # 2D box periodic in x; u = (gamma y, 0); positions at t1 wrapped back into the box: the minimum image must
    # unwrap X_j - X_i across the face, and the image queries at t0 give every particle a full support, so all
    # particles with |y - edge| > R meet the exact value (x no longer has an edge)
    gamma, T, dim, n = 1.0, 0.3, 2, 24
    x = lattice(dim, n)
    L = n * DX
    X = shear_map(x, gamma, T)
    X[:, 0] = np.mod(X[:, 0], L)
    kw = dict(period=[L, 0.0], lo=[0.0, 0.0], hi=[L, L])
    out = flow_map_gradient(snap(x, 0.0, dim, **kw), snap(X, T, dim, **kw))
    exact = shear_ftle(gamma, T)
    R = 4.0 * DX
    band = (x[:, 1] > R) & (x[:, 1] < L - R)
    err = np.max(np.abs(out["sigma"][band] - exact))
    print(f"periodic shear: exact {exact:.6g}, max |err| over {band.sum()} particles {err:.3g}")
    assert err <= 1e-4 * exact + 1e-5 / T
    # without the period the wrapped positions give a huge spurious stretch at the seam
    bad = ftle_between(snap(x, 0.0, dim), snap(X, T, dim))
    assert np.nanmax(bad) > 10 * exact


def _double_gyre_velocity(x, y, A=0.1):
    # Shadden, Lekien, Marsden 2005, eps = 0: psi = A sin(pi x) sin(pi y), u = -dpsi/dy, v = dpsi/dx
    u = -math.pi * A * np.sin(math.pi * x) * np.cos(math.pi * y)
    v = math.pi * A * np.cos(math.pi * x) * np.sin(math.pi * y)
    return u, v


def _rk4_flow_map(x, T, steps):
    p = x[:, :2].astype(np.float64).copy()
    dt = T / steps
    f = lambda q: np.stack(_double_gyre_velocity(q[:, 0], q[:, 1]), axis=1)  # noqa: E731
    for _ in range(steps):
        k1 = f(p)
        k2 = f(p + 0.5 * dt * k1)
        k3 = f(p + 0.5 * dt * k2)
        k4 = f(p + dt * k3)
        p += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    X = x.copy()
    X[:, :2] = p
    return X


def test_double_gyre_ridge_location():
    # Shadden, Lekien, Marsden 2005 double gyre on [0, 2] x [0, 1], steady (eps = 0), A = 0.1: the separatrix x = 1
    # between the gyres (stable manifold of the saddle (1, 0)) is the forward-FTLE ridge.  The flow is mirror
    # symmetric about x = 1, so the ridge lies there exactly.  T = 5 (RK4, 500 steps, float64): long enough for a
    # ridge, short enough for the lattice (dx = 0.02) to resolve the flow map; at T = 15 the shear inside the gyres
    # filaments the map below dx and the SPH gradient of it is noise (maxima 2-3 dx off x = 1, seen).  The largest
    # sigma of each lattice row with y in [0.2, 0.8], over x in [0.5, 1.5], must sit on one of the two sites
    # x = 1 -/+ dx/2, and stand out: at least 1.5 x sigma at x = 0.75 and 1.25 (measured ~2)
    dx = 0.02
    nx, ny = 100, 50
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx, indexing="ij")
    x = np.stack([gx.ravel(), gy.ravel(), np.zeros(nx * ny)], axis=1)
    T = 5.0
    X = _rk4_flow_map(x, T, 500)
    s0 = snap(x, 0.0, 2)
    s1 = snap(X, T, 2)
    for s in (s0, s1):
        s["h"], s["mass"] = 2.0 * dx, np.full(len(x), 1000.0 * dx * dx, np.float32)
    sig = ftle_between(s0, s1).reshape(nx, ny)
    xs, ys = gx[:, 0], gy[0]
    band = (xs > 0.5) & (xs < 1.5)
    rows = np.nonzero((ys > 0.2) & (ys < 0.8))[0]
    off = [abs(xs[int(np.argmax(np.where(band, sig[:, j], -np.inf)))] - 1.0) for j in rows]
    ridge = sig[np.abs(xs - 1.0) < dx][:, rows].min(axis=0)
    side = sig[(np.abs(xs - 0.75) < 0.6 * dx) | (np.abs(xs - 1.25) < 0.6 * dx)][:, rows].max(axis=0)
    print(f"double gyre: ridge max |x - 1| {max(off):.3g} m over {len(rows)} rows (dx {dx}); sigma on the ridge "
          f">= {ridge.min():.3g} 1/s, ratio to x = 0.75/1.25 >= {np.min(ridge / side):.3g}")
    assert max(off) <= 0.5 * dx + 1e-9
    assert np.all(ridge >= 1.5 * side)


def test_rejects_bad_input():
    x = lattice(2, 6)
    with pytest.raises(ConfigError, match="time"):
        ftle_between(snap(x, 1.0, 2), snap(x, 1.0, 2))
    s = snap(x, 0.0, 2)
    del s["id"]
    with pytest.raises(ConfigError, match="id"):
        ftle_between(s, snap(x, 1.0, 2))
    with pytest.raises(ConfigError, match="dim"):
        ftle_between(snap(x, 0.0, 2), snap(x, 1.0, 3))
    with pytest.raises(ConfigError, match="lam_min"):
        ftle_between(snap(x, 0.0, 2), snap(x, 1.0, 2), lam_min=2.0)


# ---------------------------------------------------------------- through a solver run and `warp-sph post --ftle`
def test_post_ftle_on_a_translating_periodic_run(tmp_path):
    # a doubly periodic box of fluid moving uniformly (no gravity, no viscosity term acts): the exact flow map is a
    # translation, F = I, sigma = 0.  The box moves 0.8 of its length in the window, so every particle crosses a
    # periodic face and the minimum image is exercised on the solver's own wrapped positions.  Tolerance 5e-3 1/s:
    # sigma = ln(1 + eps)/T with eps the relative change of neighbour separations (dx = 0.01 m), which the float32
    # positions bound: ~100 steps x 4 RK stages in the window, each rounding to ulp(0.12 m) = 7.5e-9 m, give
    # eps <= 3e-4, sigma <= 3.1e-3 1/s (measured 1.4e-4 and 5.9e-4 1/s); an error in the unwrapping gives
    # sigma ~ ln(L/dx)/T ~ 30 1/s.
    import h5py

    import warp_sph as ws
    from warp_sph.cli import main
    from warp_sph.io.hdf5 import read_snapshot

    n, L = 12, 0.12
    dx = L / n
    U = (1.0, 0.5)
    scene = ws.Scene(dim=2, dx=dx, gravity=(0.0, 0.0), model=ws.Model(c0=20.0, U_max=2.0, free_surface=False))
    scene.add_fluid_box((0.0, 0.0), (L, L), velocity=U)
    scene.set_periodic(x=True, y=True)
    scene.set_domain((0.0, 0.0), (L, L))
    run = tmp_path / "run"
    sim = ws.Simulation(scene, device="cpu", out_dir=str(run), quiet=True)
    T_out = 0.048
    sim.run(t_end=3 * T_out, output_every=T_out)
    print(f"translating run: {sim.step_count} steps")  # 153 on the CPU
    files = sorted(p for p in os.listdir(run) if p.startswith("snapshot_"))
    assert len(files) == 4
    T = 2 * T_out
    assert main(["post", str(run), "--ftle", str(T), "--device", "cpu", "--quiet"]) == 0
    for k, f in enumerate(files):
        s = read_snapshot(str(run / f))
        if k < 2:
            assert s["ftle_window"] == pytest.approx(T, rel=1e-6)
            sig = s["ftle"][s["kind"] == Kind.FLUID]
            assert np.all(np.isfinite(sig))
            print(f"translating run: snapshot {k}: max |sigma| {np.max(np.abs(sig)):.3g} 1/s over T = {T} s")
            assert np.max(np.abs(sig)) < 5e-3
        else:
            assert "ftle" not in s  # no snapshot at t + T
    # backward: snapshot 3 against snapshot 1, its own dataset, the forward one left alone
    assert main(["post", str(run), "--ftle", str(-T), "--device", "cpu", "--quiet"]) == 0
    with h5py.File(run / files[3], "r") as f:
        assert f.attrs["ftle_backward_window"] == pytest.approx(-T, rel=1e-6)
        assert np.nanmax(np.abs(f["ftle_backward"][()])) < 5e-3
    with h5py.File(run / files[0], "r") as f:
        assert "ftle" in f and "ftle_backward" not in f
    assert main(["post", str(run), "--ftle", "0", "--quiet"]) != 0
    assert main(["post", str(run), "--ftle", str(T), "--ftle-iso", "1", "--quiet"]) != 0  # 2D: no iso-surfaces
    assert main(["post", str(run), "--ftle-iso", "2", "--quiet"]) != 0


def test_ftle_iso_surface_of_a_shear_layer(tmp_path):
    # 3D lattice, flow map X = x + c (z - zc)^2 e_x: F has the single shear entry s(z) = 2 c (z - zc), so
    # sigma(z) = ln sqrt(lambda_max) / T with lambda_max of simple shear of amount s.  The surface sigma = S is the
    # pair of planes |z - zc| = s_S / (2 c), s_S the shear whose FTLE is S.  The renormalised gradient of this
    # quadratic map is exact on the symmetric lattice interior; the Shepard sampling smooths sigma(z) over h, and the
    # marching cubes interpolate linearly: vertices farther than 2h from the lattice's x / y edges must lie within
    # 0.3 dx of the planes.  The mesh is written as USD and read back.
    from pxr import Usd, UsdGeom

    from warp_sph.render.ftle_surfaces import ftle_surface, write_mesh_usd

    dim, n, T, c = 3, 16, 1.0, 40.0
    x = lattice(dim, n)
    zc = 0.5 * n * DX
    X = x.copy()
    X[:, 0] += c * (x[:, 2] - zc) ** 2
    s0 = snap(x, 0.0, dim)
    s0["phase"], s0["v"] = np.zeros(len(x), np.int32), np.zeros((len(x), 3), np.float32)
    sig = ftle_between(s0, snap(X, T, dim))
    S = shear_ftle(2.0 / T, T)  # the FTLE of a shear amount s = 2 over T
    z_plane = 2.0 / (2.0 * c)
    mesh = ftle_surface(s0, sig, S)
    assert mesh.n_faces > 0
    p = mesh.points
    R = 4.0 * DX
    lo, hi = x.min(axis=0), x.max(axis=0)
    inner = np.all((p[:, :2] - lo[:2] > R) & (hi[:2] - p[:, :2] > R), axis=1)
    inner &= (p[:, 2] - lo[2] > R) & (hi[2] - p[:, 2] > R)
    assert inner.sum() > 20
    err = np.max(np.abs(np.abs(p[inner, 2] - zc) - z_plane))
    print(f"FTLE iso-surface: {mesh.n_faces} faces, |z - zc| within {err:.3g} m of {z_plane:.3g} m "
          f"(dx {DX}) over {inner.sum()} interior vertices")
    assert err <= 0.3 * DX
    path = tmp_path / "ftle.usdc"
    write_mesh_usd(mesh, str(path))
    stage = Usd.Stage.Open(str(path))
    m = UsdGeom.Mesh(stage.GetPrimAtPath("/World/FTLE"))
    assert len(m.GetPointsAttr().Get()) == len(mesh.points)
