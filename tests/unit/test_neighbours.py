"""Neighbour search: wp.HashGrid queries as the solver uses them (warp_sph/neighbour_grid.py, the periodic images of
kernels/params.py as the neighbour loop of kernels/neighbours.py visits them) against brute force numpy.

Sets are compared exactly, with one caveat stated in `_compare`: pairs whose float64 distance lies within 1e-5 R
of R are "don't care" (float32 rounding of |x_j - x_i| may put them on either side of r < R); the tests assert that
such pairs are rare so that the comparison cannot pass trivially.
"""
import multiprocessing

import numpy as np
import pytest
import warp as wp

wp.init()

from warp_sph.kernels.params import SPHParams, periodic_image  # noqa: E402
from warp_sph.neighbour_grid import NeighbourGrid, grid_dims  # noqa: E402

# forward-only kernels, as the package's own (a module option; wp.config is left alone)
wp.set_module_options({"enable_backward": False})

DEV = "cpu"
MAXN = wp.constant(96)  # neighbour-list capacity per point
BAND = 1e-5  # relative half-width of the "r == R" band left out of the comparison


# ============================================================================ test kernels
@wp.kernel
def k_query(
    grid: wp.uint64, x: wp.array(dtype=wp.vec3), R: float,
    nbr: wp.array2d(dtype=wp.int32), cnt: wp.array(dtype=wp.int32), cand: wp.array(dtype=wp.int32),
):
    i = wp.tid()
    xi = x[i]
    c = int(0)
    nc = int(0)
    q = wp.hash_grid_query(grid, xi, R)
    j = int(0)
    while wp.hash_grid_query_next(q, j):
        nc += 1
        if wp.length(x[j] - xi) < R:
            if c < MAXN:
                nbr[i, c] = j
            c += 1
    cnt[i] = c
    cand[i] = nc


@wp.kernel
def k_query_periodic(
    grid: wp.uint64, x: wp.array(dtype=wp.vec3), prm: SPHParams, nimg: int, img0: int,
    nbr: wp.array2d(dtype=wp.int32), cnt: wp.array(dtype=wp.int32),
):
    # the image loop of kernels/neighbours.py (hash-grid path): images img0 .. img0 + nimg - 1
    i = wp.tid()
    xi = x[i]
    c = int(0)
    for img in range(nimg):
        use, shift = periodic_image(img + img0, xi, prm)
        if use:
            q = wp.hash_grid_query(grid, xi + shift, prm.R)
            j = int(0)
            while wp.hash_grid_query_next(q, j):
                x_ji = x[j] - xi - shift
                if wp.length(x_ji) < prm.R:
                    if c < MAXN:
                        nbr[i, c] = j
                    c += 1
    cnt[i] = c



@wp.kernel
def k_img(xs: wp.array(dtype=wp.vec3), prm: SPHParams, use_out: wp.array2d(dtype=wp.int32),
          shift_out: wp.array2d(dtype=wp.vec3)):
    i, img = wp.tid()
    use, shift = periodic_image(img, xs[i], prm)
    use_out[i, img] = wp.where(use, 1, 0)
    shift_out[i, img] = shift


# ============================================================================ helpers
def _points(rng, n, lo, hi, dim):
    x = rng.uniform(lo, hi, size=(n, 3))
    if dim == 2:
        x[:, 2] = 0.0
    return x.astype(np.float32)


def _run_query(grid_id, x, R):
    n = len(x)
    nbr = wp.full((n, int(MAXN)), -1, dtype=wp.int32, device=DEV)
    cnt = wp.zeros(n, dtype=wp.int32, device=DEV)
    cand = wp.zeros(n, dtype=wp.int32, device=DEV)
    xa = wp.array(x, dtype=wp.vec3, device=DEV)
    wp.launch(k_query, n, [grid_id, xa, R, nbr, cnt, cand], device=DEV)
    return nbr.numpy(), cnt.numpy(), cand.numpy()


def _brute(x, R, period=None):
    """Pairwise float64 distances (minimum image along axes with period > 0)."""
    x = x.astype(np.float64)
    d = x[None, :, :] - x[:, None, :]
    if period is not None:
        for a in range(3):
            if period[a] > 0:
                d[:, :, a] -= period[a] * np.round(d[:, :, a] / period[a])
    return np.linalg.norm(d, axis=2)


def _compare(nbr, cnt, r, R):
    """Exact set equality with brute force r < R, except pairs within BAND*R of R.  Each pair must appear once."""
    assert cnt.max() <= int(MAXN)
    sure = r < R * (1 - BAND)
    maybe = r < R * (1 + BAND)
    n_band = int(np.sum(maybe & ~sure))
    assert n_band <= max(4, 1e-3 * sure.sum()), n_band
    for i in range(len(cnt)):
        found = nbr[i, : cnt[i]]
        assert len(np.unique(found)) == len(found), f"particle {i}: a neighbour is listed twice"
        fs = set(found.tolist())
        want = set(np.nonzero(sure[i])[0].tolist())
        allowed = set(np.nonzero(maybe[i])[0].tolist())
        assert want <= fs, f"particle {i}: missing neighbours {sorted(want - fs)}"
        assert fs <= allowed, f"particle {i}: spurious neighbours {sorted(fs - allowed)}"
    return int(sure.sum())


# ============================================================================ tests
@pytest.mark.parametrize("dim", [2, 3])
def test_neighbour_grid_equals_brute_force(dim):
    rng = np.random.default_rng(10 + dim)
    lo, hi = -1.3, 0.7
    R = 0.35 if dim == 3 else 0.15
    n = 600
    x = _points(rng, n, lo, hi, dim)
    # points on cell boundaries (negative, zero and positive multiples of the cell width) and a duplicate
    cell = R * 1.0001
    k = np.arange(-3, 2)
    edge = np.stack([k * cell, np.roll(k, 1) * cell, (np.roll(k, 2) * cell) if dim == 3 else 0 * k], axis=1)
    x = np.concatenate([x, edge.astype(np.float32), x[:1]])
    lo3, hi3 = np.full(3, lo), np.full(3, hi)
    if dim == 2:
        lo3[2] = hi3[2] = 0.0
    ng = NeighbourGrid(lo3, hi3, R, dim, len(x), DEV)
    if dim == 2:
        assert ng.dims[2] == 1
    assert ng.cell >= R
    xa = wp.array(x, dtype=wp.vec3, device=DEV)
    ng.build(xa)
    nbr, cnt, cand = _run_query(ng.id, x, R)
    npairs = _compare(nbr, cnt, _brute(x, R), R)
    assert npairs > 5 * len(x)  # non-trivial: several neighbours per point on average
    assert 0 in nbr[-1, : cnt[-1]] and len(x) - 1 in nbr[0, : cnt[0]]  # the duplicate and the original


@pytest.mark.parametrize("dim", [2, 3])
def test_aliased_buckets_removed_by_distance_test(dim):
    """grid_dims capped to a few cells: distant cells share buckets, the query returns many far points,
    and the r < R test must remove all of them."""
    rng = np.random.default_rng(20 + dim)
    lo, hi = -1.3, 0.7
    R = 0.25 if dim == 3 else 0.12
    x = _points(rng, 500, lo, hi, dim)
    lo3, hi3 = np.full(3, lo), np.full(3, hi)
    if dim == 2:
        lo3[2] = hi3[2] = 0.0
    cell = R * 1.0001
    # smallest caps grid_dims terminates for (see test_grid_dims_terminates_for_tiny_cap): 4x4x1 / 4x4x4 buckets
    cap = 16 if dim == 2 else 64
    dims = grid_dims(lo3, hi3, cell, dim, len(x), max_cells=cap)
    assert np.prod(dims) <= cap
    full = grid_dims(lo3, hi3, cell, dim, len(x))
    assert np.prod(full) > 8 * np.prod(dims)  # the domain really spans many more cells than buckets
    g = wp.HashGrid(*dims, device=DEV)
    g.build(wp.array(x, dtype=wp.vec3, device=DEV), cell)
    nbr, cnt, cand = _run_query(g.id, x, R)
    _compare(nbr, cnt, _brute(x, R), R)
    assert cand.sum() > 5 * cnt.sum()  # aliasing really happened


def test_aliased_hashgrid_4x4x4():
    rng = np.random.default_rng(30)
    R = 0.2
    x = _points(rng, 500, -1.3, 0.7, 3)  # 10 cells per axis over 4 buckets per axis
    g = wp.HashGrid(4, 4, 4, device=DEV)
    g.build(wp.array(x, dtype=wp.vec3, device=DEV), R)
    nbr, cnt, cand = _run_query(g.id, x, R)
    _compare(nbr, cnt, _brute(x, R), R)
    assert cand.sum() > 2 * cnt.sum()


def _periodic_params(lo, hi, period, R):
    prm = SPHParams()
    prm.R = float(R)
    prm.h = float(R) / 2.0
    prm.period = wp.vec3(*[float(p) for p in period])
    prm.box_lo = wp.vec3(*[float(v) for v in lo])
    prm.box_hi = wp.vec3(*[float(v) for v in hi])
    return prm


@pytest.mark.parametrize(
    "dim,lo,hi,periodic,R",
    [
        (2, (-1.3, -0.4, 0.0), (0.7, 0.5, 0.0), (True, True, False), 0.2),
        (2, (-1.3, -0.4, 0.0), (0.7, 0.5, 0.0), (True, False, False), 0.2),
        (3, (-1.3, -1.3, -1.3), (0.7, 0.7, 0.7), (True, True, True), 0.3),
        (3, (-1.3, -0.3, -0.7), (0.7, 0.5, 0.1), (False, True, True), 0.3),
    ],
)
def test_periodic_images_equal_minimum_image(dim, lo, hi, periodic, R):
    rng = np.random.default_rng(40 + dim)
    lo, hi = np.array(lo), np.array(hi)
    period = np.where(periodic, hi - lo, 0.0)
    assert np.all(period[period > 0] >= 2 * R)  # as Scene.build enforces: at most one image within R
    n = 500 if dim == 3 else 400
    x = rng.uniform(lo, hi, size=(n, 3))
    # particles on and next to the faces
    x[:4, 0] = [lo[0], lo[0] + 1e-4, hi[0] - 1e-4, lo[0] + R]
    if dim == 2:
        x[:, 2] = 0.0
    x = x.astype(np.float32)
    prm = _periodic_params(lo, hi, period, R)
    ng = NeighbourGrid(lo, hi, R, dim, n, DEV)
    ng.build(wp.array(x, dtype=wp.vec3, device=DEV))
    nbr = wp.full((n, int(MAXN)), -1, dtype=wp.int32, device=DEV)
    cnt = wp.zeros(n, dtype=wp.int32, device=DEV)
    nimg, img0 = (9, 9) if dim == 2 else (27, 0)
    wp.launch(k_query_periodic, n, [ng.id, wp.array(x, dtype=wp.vec3, device=DEV), prm, nimg, img0, nbr, cnt],
              device=DEV)
    nbr, cnt = nbr.numpy(), cnt.numpy()
    r_min = _brute(x, R, period)
    npairs = _compare(nbr, cnt, r_min, R)
    # the periodic images matter: plain (non-periodic) distances give fewer pairs
    assert npairs > np.sum(_brute(x, R) < R * (1 - BAND))
    assert npairs > 5 * n


def test_periodic_image_encoding():
    """img = (ox+1) + 3 (oy+1) + 9 (oz+1); 2D uses img 9..17 (oz = 0).  Images are used only near the face."""
    R = 0.2
    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([1.0, 2.0, 3.0])
    prm = _periodic_params(lo, hi, hi - lo, R)


    xs = np.array([[0.1, 1.95, 1.5], [0.5, 1.0, 1.5], [0.95, 0.05, 2.9]], np.float32)
    use = wp.zeros((3, 27), dtype=wp.int32, device=DEV)
    sh = wp.zeros((3, 27), dtype=wp.vec3, device=DEV)
    wp.launch(k_img, (3, 27), [wp.array(xs, dtype=wp.vec3, device=DEV), prm, use, sh], device=DEV)
    use, sh = use.numpy(), sh.numpy()
    P = hi - lo
    for img in range(27):
        o = np.array([img % 3 - 1, (img // 3) % 3 - 1, img // 9 - 1], float)
        np.testing.assert_array_equal(sh[0, img], o * P)
    # x near lo_x (use +P_x) and near hi_y (use -P_y): images (0,0,0), (+1,0,0), (0,-1,0), (+1,-1,0)
    want0 = {13, 14, 10, 11}
    assert set(np.nonzero(use[0])[0].tolist()) == want0
    assert set(np.nonzero(use[1])[0].tolist()) == {13}  # interior particle: itself only
    # near hi_x (-x), lo_y (+y), hi_z (-z): 8 images
    want2 = {(ox + 1) + 3 * (oy + 1) + 9 * (oz + 1) for ox in (0, -1) for oy in (0, 1) for oz in (0, -1)}
    assert set(np.nonzero(use[2])[0].tolist()) == want2
    assert all(9 <= i < 18 for i in want0)  # the 2D slice holds the in-plane images


def _grid_dims_child(max_cells, dim, q):
    q.put(grid_dims(np.full(3, -1.3), np.full(3, 0.7), 0.25, dim, 500, max_cells=max_cells))


@pytest.mark.parametrize("dim,cap", [(2, 8), (3, 27)])
def test_grid_dims_terminates_for_tiny_cap(dim, cap):
    ctx = multiprocessing.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=_grid_dims_child, args=(cap, dim, q))
    p.start()
    p.join(1.0)
    hung = p.is_alive()
    if hung:
        p.terminate()
        p.join()
    assert not hung, f"grid_dims(max_cells={cap}, dim={dim}) did not return within 1 s"
    assert np.prod(q.get()) <= cap
