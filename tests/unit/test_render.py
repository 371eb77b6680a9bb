"""Offline renderer: known scenes against analytic answers.

- a sphere mesh seen by a pinhole camera projects to the conic of its tangent cone; on the image plane z = 1 that
  ellipse has area pi K / sqrt(A cos^2 a) (A = cos^2 a - sin^2 t, K = sin^2 t cos^2 t / A + cos^2 t - cos^2 a; a the
  cone's half-angle, sin a = r / d, t the angle between the optical axis and the centre): the count of pixels that hit
  the sphere must be within 2% of it (an icosphere of 5120 faces is 0.1% smaller than the sphere);
- an orthographic camera sees a disc of pi r^2; a plane of particles (spheres) the sum of their ellipses;
- background pixels hold the background colour exactly; Lambert shading at the centre of a head-lit sphere is the
  albedo; particles carry their field's colour;
- slice maps of a shear flow u = (a (z - z0), 0, 0): |u| = a (z - z0) and omega_y = a, so every interior pixel has a
  known colour; the colour bar shows the colour map from vmax (top) to vmin (bottom) where the layout puts it.
"""
import math

import numpy as np
import pytest
import warp as wp

wp.init()

from warp_sph.render import colormaps  # noqa: E402
from warp_sph.render.raycast import SPHERES, Camera, Lighting, MeshPart, Renderer, Spheres, fit_camera  # noqa: E402

DEV = "cpu"
BG = (0.2, 0.3, 0.4)


def icosphere(n_sub):
    t = (1 + 5**0.5) / 2
    v = np.array([(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
                  (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)], float)
    f = np.array([(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
                  (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
                  (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)])
    v /= np.linalg.norm(v, axis=1)[:, None]
    for _ in range(n_sub):
        e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        u, inv = np.unique(e, axis=0, return_inverse=True)
        m = v[u[:, 0]] + v[u[:, 1]]
        m /= np.linalg.norm(m, axis=1)[:, None]
        mid = len(v) + inv.reshape(3, -1).T
        v = np.concatenate([v, m])
        a, b, c = f.T
        ab, bc, ca = mid.T
        f = np.concatenate([np.stack(s, 1) for s in ((a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca))])
    return v, f


def projected_sphere_area_px(centre, r, cam: Camera, height):
    """Analytic area [px^2] of the perspective image of a sphere (the tangent cone cut by the image plane)."""
    f, _, _ = cam.basis()
    c = np.asarray(centre, float) - np.asarray(cam.eye, float)
    d = np.linalg.norm(c)
    cos_t = float(c @ f) / d
    sin2_t = 1.0 - cos_t**2
    cos2_a = 1.0 - (r / d) ** 2
    A = cos2_a - sin2_t
    K = sin2_t * cos_t**2 / A + cos_t**2 - cos2_a
    return math.pi * K / math.sqrt(A * cos2_a) * cam.focal_px(height) ** 2


# ---------------------------------------------------------------------------------------------- pictures (matplotlib)
def test_plain_image_round_trip(tmp_path):
    mpimg = pytest.importorskip("matplotlib.image")
    from warp_sph.render.figure import write_image

    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (7, 13, 3), dtype=np.uint8)
    p = write_image(tmp_path / "a.png", img)
    back = mpimg.imread(p)
    assert back.shape[:2] == (7, 13)
    np.testing.assert_array_equal(np.rint(back[..., :3] * 255).astype(np.uint8), img)
    assert [f.name for f in tmp_path.iterdir()] == ["a.png"]  # written atomically: no temporary left behind


@pytest.mark.parametrize("size", [(160, 90), (1920, 1080), (333, 201)])
def test_compose_keeps_the_ray_cast_pixels_and_draws_the_colour_bar(tmp_path, size):
    """The ray-cast image fills the PNG pixel for pixel at exactly --width x --height; the title sits in the upper
    left corner and the colour bar (viridis from vmin at its bottom to vmax at its top) at the right edge."""
    mpimg = pytest.importorskip("matplotlib.image")
    from warp_sph.render.figure import save_figure
    from warp_sph.render.views import compose

    W, H = size
    rng = np.random.default_rng(2)
    img = np.repeat(np.repeat(rng.random((H // 10 + 1, W // 10 + 1, 3)), 10, 0), 10, 1)[:H, :W].astype(np.float32)
    fig = compose(img, "title t = 0.5 s", bar=("viridis", 0.0, 2.0, "|u| [m/s]"))
    path = save_figure(fig, tmp_path / "c.png")
    back = mpimg.imread(path)[..., :3]
    assert back.shape == (H, W, 3)
    want = np.rint(img * 255) / 255
    same = np.all(np.abs(back - want) < 0.6 / 255, axis=2)
    assert same.mean() > 0.75  # everything but the title and the colour bar with its labels
    assert same[H // 2, : W // 2].all() and same[-H // 10:, : W // 2].all()  # left half below the title: untouched
    assert not same[: H // 10, : W // 4].all()  # the title's ink
    # the colour bar: the column of the image, from the right, whose pixels run through viridis from bottom to top
    cax = fig.axes[0]
    b = cax.get_window_extent()
    x = int(round(0.5 * (b.x0 + b.x1)))
    rows = np.arange(int(np.ceil(H - b.y1)) + 2, int(np.floor(H - b.y0)) - 2)  # inside its frame
    t = (H - rows - 0.5 - b.y0) / (b.y1 - b.y0)
    np.testing.assert_allclose(back[rows, x], colormaps.apply("viridis", t), atol=0.03)
    assert W // 2 < b.x0 < b.x1 < W


# ---------------------------------------------------------------------------------------------- mesh silhouettes
@pytest.mark.parametrize("offset_deg", [0.0, 14.0])
def test_sphere_silhouette_area_perspective(offset_deg):
    v, f = icosphere(4)
    r, dist = 0.5, 3.0
    W, H = 320, 240
    cam = Camera((0.0, -dist, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 40.0)
    a = math.radians(offset_deg)  # move the sphere off the optical axis (to the right): an ellipse
    centre = np.array([dist * math.tan(a) * 0.9, 0.0, 0.0])
    albedo = (0.8, 0.2, 0.2)
    R = Renderer([MeshPart(v * r + centre, f, albedo)], None, DEV)
    fr = R.render(cam, W, H, 1, Lighting(direction=(0.0, -1.0, 0.0), ambient=0.3, background=BG))
    area = np.count_nonzero(fr.part >= 0)
    exact = projected_sphere_area_px(centre, r, cam, H)
    assert abs(area / exact - 1.0) < 0.02, (area, exact)
    # background exactly where nothing is hit
    bg = fr.part < 0
    np.testing.assert_allclose(fr.colour[bg], np.broadcast_to(BG, (bg.sum(), 3)), atol=1e-6)
    assert np.all(np.isinf(fr.depth[bg]))
    if offset_deg == 0.0:  # head-lit centre: n.l = 1, colour = albedo (ambient + (1 - ambient) * 1)
        np.testing.assert_allclose(fr.colour[H // 2, W // 2], albedo, atol=5e-3)
        assert abs(fr.depth[H // 2, W // 2] - (dist - r)) < 1e-3 * dist


def test_sphere_orthographic_area_and_shadow():
    v, f = icosphere(4)
    r = 0.4
    cam = Camera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.0, ortho_height=2.0)
    W = H = 200
    # a floor below the sphere, lit from straight above: the sphere's shadow on it is a disc of radius r
    floor = MeshPart(np.array([[-3, -3, -1], [3, -3, -1], [3, 3, -1], [-3, 3, -1]], float),
                     np.array([[0, 1, 2], [0, 2, 3]]), (1.0, 1.0, 1.0))
    R = Renderer([MeshPart(v * r, f, (1.0, 1.0, 1.0)), floor], None, DEV)
    px_per_m = H / 2.0
    fr = R.render(cam, W, H, 1, Lighting(direction=(0.0, 0.0, 1.0), ambient=0.2, background=BG))
    sphere = fr.part == 0
    assert abs(sphere.sum() / (math.pi * (r * px_per_m) ** 2) - 1.0) < 0.02
    assert np.all(fr.part[~sphere] == 1)  # the floor fills the rest of the view
    lit = R.render(cam, W, H, 1, Lighting(direction=(0.0, 0.0, 1.0), ambient=0.2, background=BG, shadows=True))
    np.testing.assert_allclose(lit.colour[0, 0], (1.0, 1.0, 1.0), atol=1e-5)  # floor in the light
    # seen from above the shadow hides under the sphere; from an oblique camera it shows as ambient-only floor
    cam2 = Camera((0.0, -5.0, 3.0), (0.0, 0.0, -1.0), (0.0, 0.0, 1.0), 0.0, ortho_height=3.0)
    lit2 = R.render(cam2, W, H, 1, Lighting(direction=(0.0, 0.0, 1.0), ambient=0.2, background=BG, shadows=True))
    dark = (lit2.part == 1) & (np.abs(lit2.colour[..., 0] - 0.2) < 1e-4)
    # shadow: a disc of radius r on the floor, seen at elevation e: an ellipse of area pi r^2 sin(e) in the image
    # (the sphere's image, 1 cos(e) above it, does not cover it: 1 cos(e) > r + r sin(e))
    e = math.atan2(3.0 - (-1.0), 5.0)
    assert math.cos(e) > r + r * math.sin(e)
    shadow = math.pi * r**2 * math.sin(e) * (H / 3.0) ** 2
    assert abs(dark.sum() / shadow - 1.0) < 0.03, (dark.sum(), shadow)


# ---------------------------------------------------------------------------------------------- particles
def test_plane_of_particles_area_and_colour():
    n, s, r = 7, 0.3, 0.1  # 7 x 7 spheres of radius r, spacing s, in the plane y = 0, facing the camera
    g = (np.arange(n) - (n - 1) / 2) * s
    X, Z = np.meshgrid(g, g, indexing="ij")
    centres = np.stack([X.ravel(), np.zeros(n * n), Z.ravel()], axis=1)
    field = np.linspace(0.0, 1.0, n * n)
    colours = colormaps.apply("viridis", field)
    cam = Camera((0.0, -6.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 30.0)
    W, H = 400, 300
    R = Renderer([], Spheres(centres, np.full(n * n, r), colours), DEV)
    fr = R.render(cam, W, H, 1, Lighting(direction=(0.0, -1.0, 0.0), ambient=0.25, background=BG))
    hits = fr.part == SPHERES
    exact = sum(projected_sphere_area_px(c, r, cam, H) for c in centres)
    assert abs(hits.sum() / exact - 1.0) < 0.02, (hits.sum(), exact)
    assert np.all(fr.part[~hits] == -1)
    # the centre sphere (index 24) is head-lit at its image centre: its colour is the colour map's at its field
    np.testing.assert_allclose(fr.colour[H // 2, W // 2], colours[(n * n) // 2], atol=5e-3)
    # every sphere's projected centre pixel carries its own colour (shade cos of the ray angle >= 0.98)
    px, py, _ = cam.project(centres, W, H)
    got = fr.colour[py.astype(int), px.astype(int)]
    ratio = got / np.maximum(colours, 1e-3)
    assert np.all(np.abs(ratio[colours > 0.1] - 1.0) < 0.03)


def test_fit_camera_contains_scene():
    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0, 0.5])
    cam = fit_camera(lo, hi, (-1.0, 2.0, -1.0), (0, 0, 1), 35.0, 16 / 9)
    corners = np.array([[x, y, z] for x in (0, 2) for y in (0, 1) for z in (0, 0.5)], float)
    px, py, z = cam.project(corners, 320, 180)
    assert np.all(z > 0) and np.all((px > 0) & (px < 320) & (py > 0) & (py < 180))


# ---------------------------------------------------------------------------------------------- slices
def shear_snapshot(dim=3, a=2.0, dx=0.02, n=(20, 6, 12)):
    """A particle lattice (box [0, n dx]) with u = (a (z - z0), 0, 0) (z0 = -0.1: |u| > 0), omega_y = a; and a row of
    wall particles further out, so that the slice region is larger than the fluid."""
    ax = [(np.arange(k) + 0.5) * dx for k in n[:dim]]
    P = np.stack([g.ravel() for g in np.meshgrid(*ax, indexing="ij")], axis=1)
    x = np.zeros((len(P), 3), np.float32)
    x[:, :dim] = P
    vert = 2 if dim == 3 else 1
    v = np.zeros((len(P), dim), np.float32)
    v[:, 0] = a * (x[:, vert] + 0.1)
    om = np.zeros((len(P), 3), np.float32)
    om[:, 1 if dim == 3 else 2] = a if dim == 3 else -a  # 2D: u = (a (y - y0), 0): omega_z = -a
    wall = np.zeros((4, 3), np.float32)
    hi = np.array([k * dx for k in n[:dim]] + [0.0] * (3 - dim))
    wall[:, 0] = [-0.1, hi[0] + 0.1, -0.1, hi[0] + 0.1]
    wall[:, vert] = [-0.05, -0.05, hi[vert] + 0.1, hi[vert] + 0.1]
    if dim == 3:
        wall[:, 1] = 0.5 * hi[1]
    N = len(x) + 4
    rho = np.full(N, 1000.0)
    return {"dim": dim, "dx": dx, "h": 1.5 * dx if dim == 3 else 2.0 * dx, "time": 0.25, "scene": "shear",
            "gravity": np.array([0.0, 0.0, -9.81][:dim] if dim == 3 else [0.0, -9.81]),
            "x_full": np.concatenate([x, wall]), "v": np.concatenate([v, np.zeros((4, dim), np.float32)]),
            "mass": rho * dx**dim, "rho": rho, "kind": np.r_[np.zeros(len(x), int), np.ones(4, int)],
            "phase": np.zeros(N, int), "vorticity": np.concatenate([om, np.zeros((4, 3), np.float32)])}


@pytest.mark.parametrize("dim", [3, 2])
def test_slice_shear_flow_colours_and_colour_bar(dim, tmp_path):
    """The slice maps written as PNG and read back: every interior pixel of the shear flow's |u| map has the colour
    of a (z - z0), outside the fluid the page shows; the colour bar runs from vmin (bottom) to vmax (top)."""
    mpimg = pytest.importorskip("matplotlib.image")
    from warp_sph.render.slices import NO_DATA, slice_image

    a, dx = 2.0, 0.02
    snap = shear_snapshot(dim, a, dx, (20, 6, 12) if dim == 3 else (20, 12))
    W, H = 480, 300
    vmax = 1.0
    si = slice_image(snap, "speed", W, H, vrange=(0.0, vmax), device=DEV)
    img = mpimg.imread(si.save(tmp_path / "speed.png"))[..., :3]
    assert img.shape == (H, W, 3)
    x0, y0, x1, y1 = si.plot
    assert si.plane.horizontal == 0 and si.plane.vertical == (2 if dim == 3 else 1)
    px_per_m = (x1 - x0) / (si.plane.hi[0] - si.plane.lo[0])
    assert abs((y1 - y0) / (si.plane.hi[1] - si.plane.lo[1]) / px_per_m - 1.0) < 0.02  # equal scales
    # pixel centres -> world (h, v); interior: more than one support radius inside the fluid box
    hh = si.plane.lo[0] + (np.arange(x0, x1) - x0 + 0.5) / px_per_m
    vv = si.plane.lo[1] + (y1 - np.arange(y0, y1) - 0.5) / px_per_m
    V, Hh = np.meshgrid(vv, hh, indexing="ij")
    n = (20, 12)  # fluid box along (horizontal, vertical), in dx
    R = 2.0 * snap["h"]
    inner = (Hh > R) & (Hh < n[0] * dx - R) & (V > R) & (V < n[1] * dx - R)
    assert inner.sum() > 200
    want = colormaps.apply("viridis", a * (V + 0.1) / vmax)
    got = img[y0:y1, x0:x1]
    assert np.max(np.abs(got[inner] - want[inner])) < 0.03
    # outside the fluid (beyond the free boundary by a support radius, inside the frame): the no-data colour
    far = (Hh > n[0] * dx + R) | (V > n[1] * dx + R)
    far[:2], far[-2:], far[:, :2], far[:, -2:] = False, False, False, False  # the axes' frame
    assert far.sum() > 200
    np.testing.assert_array_equal(got[far], np.broadcast_to(np.asarray(NO_DATA, np.float32), (far.sum(), 3)))
    # the colour bar: right of the plot, the map from vmax (top row) to vmin (bottom row)
    bx0, by0, bx1, by1 = si.bar
    assert bx0 > x1 and bx1 < W and by0 >= 0 and by1 <= H
    rows = np.arange(by0 + 2, by1 - 2)
    t = 1.0 - (rows - by0 + 0.5) / (by1 - by0)
    np.testing.assert_allclose(img[rows, (bx0 + bx1) // 2], colormaps.apply("viridis", t), atol=0.03)
    # vorticity: uniform omega_y = a (3D; -a = omega_z in 2D, shown reversed: red = clockwise in both)
    sv = slice_image(snap, "vorticity", W, H, vrange=(-2 * a, 2 * a), device=DEV)
    vimg = mpimg.imread(sv.save(tmp_path / "vorticity.png"))[..., :3]
    gv = vimg[y0:y1, x0:x1]
    want_v = colormaps.apply("coolwarm", 0.75)  # red side: the shear u = a z turns clockwise in the image
    assert np.max(np.abs(gv[inner] - want_v)) < 0.03
    top = vimg[sv.bar[1] + 2, (sv.bar[0] + sv.bar[2]) // 2]
    np.testing.assert_allclose(top, colormaps.apply("coolwarm", 1.0 if dim == 3 else 0.0), atol=0.03)
    # the figure as vector output too: the title and the colour bar's label are text in the SVG
    svg = open(sv.save(tmp_path / "vorticity.svg")).read()
    assert "t = 0.25 s" in svg and "1/s" in svg


def periodic_tgv_snapshot(n, L=1.0, U=1.0):
    """A 2D Taylor-Green lattice (t = 0) in the periodic box [0, L]^2: fluid only, no walls."""
    from warp_sph.reference import taylor_green_2d_velocity

    dx = L / n
    g = (np.arange(n) + 0.5) * dx
    X, Y = np.meshgrid(g, g, indexing="ij")
    x = np.stack([X.ravel(), Y.ravel(), np.zeros(n * n)], axis=1).astype(np.float32)
    v = taylor_green_2d_velocity(x.astype(np.float64), 0.0, U, 100.0, L)[:, :2].astype(np.float32)
    N = len(x)
    rho = np.full(N, 1000.0)
    return {"dim": 2, "dx": dx, "h": 2.0 * dx, "time": 0.0, "scene": "tgv", "gravity": np.zeros(2),
            "period": np.array([L, L, 0.0]), "domain_lo": np.zeros(3), "domain_hi": np.array([L, L, 0.0]),
            "x_full": x, "v": v, "mass": rho * dx * dx, "rho": rho, "kind": np.zeros(N, int), "phase": np.zeros(N, int),
            "vorticity": np.zeros((N, 3), np.float32)}


def test_slice_of_a_periodic_box_is_whole_up_to_its_faces():
    """Periodic axes: the slice spans one period and the kernel sums there take the particles across the face, so the
    Shepard-interpolated |u| of a Taylor-Green field at a face equals its value half a period inside (|u| has period
    L/2 along x and y), and meets |u| exact as well as inside.  Without the periodic images the sum W V falls to ~1/2
    within a support radius of a face: no data there, or a biased value."""
    from warp_sph.render.slices import mid_plane, sample_plane

    n, L = 32, 1.0
    snap = periodic_tgv_snapshot(n, L)
    plane = mid_plane(snap)
    assert plane.lo == (0.0, 0.0) and plane.hi == (L, L)  # one period, not the particles' extent dx/2 .. L - dx/2
    m = 64
    speed, _, inside = sample_plane(snap, plane, L / m, device=DEV)
    assert speed.shape == (m + 1, m + 1) and inside.all()
    half = m // 2  # nodes 0 and m lie on the faces, node m/2 in the middle
    np.testing.assert_allclose(speed[:, : half + 1], speed[:, half:], atol=2e-4)  # shifted by L/2 along x
    np.testing.assert_allclose(speed[: half + 1, :], speed[half:, :], atol=2e-4)  # along y
    g = np.arange(m + 1) * (L / m)
    Xg, Yg = np.meshgrid(g, g, indexing="xy")  # row = vertical (y), column = horizontal (x)
    exact = np.hypot(np.cos(2 * np.pi * Xg) * np.sin(2 * np.pi * Yg), np.sin(2 * np.pi * Xg) * np.cos(2 * np.pi * Yg))
    # away from the stagnation points (where |u| has a cone that the kernel rounds off) the smoothing of sin, cos at
    # h = 2 dx is a few % of U: measured 4.1% at the maxima
    smooth = exact > 0.5
    assert np.abs(speed - exact)[smooth].max() < 0.06
