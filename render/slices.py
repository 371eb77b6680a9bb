"""Slice maps (seed Figs. 2-3): a mid-plane scalar field of the fluid, |u| or the vorticity component normal to the
plane, drawn with matplotlib (render/figure.py: the `charts` extra) with a colour bar and labelled axes.

Fields at a plane node x (kernels/post.py sample_grid): Shepard-normalised sum_j f_j W(x - x_j) V_j / sum_j W V_j,
V_j = m_j / rho_j over the fluid particles, and "outside the fluid" where sum_j W V_j < 1/2 (drawn in NO_DATA).
3D: the plane is normal to the horizontal axis that is not x (the z-x plane for z up), through the middle of the
particles' bounding box; 2D: the x-y plane itself.  The vorticity component normal to the plane is drawn with red =
clockwise as seen in the image (the seed's convention): in the z-x plane (x right, z up, looking along +y) that is
omega_y > 0; in a 2D x-y plane (looking along -z) omega_z < 0, so there the colour bar runs reversed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from warp_sph.errors import ConfigError
from warp_sph.kernels.kernel_fn import wendland_c2_alpha
from warp_sph.kernels.post import sample_grid
from warp_sph.post.sampling import ParticleField, fluid_images, periodic_box

from .figure import DPI, font_size, mpl_cmap, new_figure, plane_image, require_matplotlib, save_figure

FIELDS = ("speed", "vorticity")
NO_DATA = (1.0, 1.0, 1.0)  # outside the fluid: the page colour, as in the seed
AXIS_NAMES = "xyz"


@dataclass
class Plane:
    normal: int  # axis index normal to the plane
    horizontal: int  # axis drawn left to right
    vertical: int  # axis drawn bottom to top
    position: float  # [m] along the normal
    lo: tuple  # (h, v) lower corner of the drawn region [m]
    hi: tuple


def mid_plane(snap: dict, normal=None, position=None) -> Plane:
    """The slice plane of a snapshot: 2D the x-y plane; 3D normal to the horizontal axis other than x (up axis from
    gravity, default z), through the middle of all particles; region: the particles' extent in the plane (one period
    along a periodic axis)."""
    dim = int(snap["dim"])
    x = np.asarray(snap["x_full"], np.float64)
    if dim == 2:
        n, hz, vt = 2, 0, 1
    else:
        g = np.asarray(snap.get("gravity", (0.0, 0.0, -9.81)), float)
        up = int(np.argmax(np.abs(g))) if np.any(g != 0) else 2
        if normal is None:
            normal = [a for a in range(3) if a != up and a != 0][0] if up != 0 else 1
        if normal not in (0, 1, 2):
            raise ConfigError(f"slice normal axis must be 0, 1 or 2, got {normal!r}")
        n = int(normal)
        rest = [a for a in range(3) if a != n]
        vt = up if up in rest else rest[1]
        hz = [a for a in rest if a != vt][0]
    lo, hi = periodic_box(snap, x.min(axis=0), x.max(axis=0))  # a periodic axis: one whole period
    pos = 0.5 * (lo[n] + hi[n]) if position is None else float(position)
    if dim == 3 and not lo[n] <= pos <= hi[n]:
        raise ConfigError(f"slice position {pos:g} m is outside the particles' range [{lo[n]:g}, {hi[n]:g}] m "
                          f"along {AXIS_NAMES[n]}")
    return Plane(n, hz, vt, float(pos), (float(lo[hz]), float(lo[vt])), (float(hi[hz]), float(hi[vt])))


def sample_plane(snap: dict, plane: Plane, spacing: float, device="cpu"):
    """(speed, omega_n, inside) on the plane grid of `spacing` [m]: arrays (n_v, n_h), row 0 at the bottom."""
    dim = int(snap["dim"])
    f = np.asarray(snap["kind"]) == 0
    k, x, vol, v = fluid_images(snap)
    speed = np.linalg.norm(v, axis=1)
    if "vorticity" in snap:
        om = np.asarray(snap["vorticity"], np.float32)[f][k][:, plane.normal]
    else:
        from warp_sph.post.diagnostics import diagnostics_from_snapshot

        om = diagnostics_from_snapshot(snap, device)["vorticity"][f][k][:, plane.normal]
    pf = ParticleField(x, vol, float(snap["h"]), device, Q=om, speed=speed, water=np.ones(len(x), np.int32))
    if dim == 2:
        pf.alpha = wendland_c2_alpha(2, pf.h)  # V_j are areas in 2D: the 2D kernel normalises sum W V to 1
    nh = max(2, int(math.floor((plane.hi[0] - plane.lo[0]) / spacing)) + 1)
    nv = max(2, int(math.floor((plane.hi[1] - plane.lo[1]) / spacing)) + 1)
    shape = [1, 1, 1]
    shape[plane.horizontal], shape[plane.vertical] = nh, nv
    lower = [0.0, 0.0, 0.0]
    lower[plane.horizontal], lower[plane.vertical] = plane.lo
    lower[plane.normal] = plane.position if dim == 3 else 0.0
    out = [wp.zeros(tuple(shape), dtype=float, device=device) for _ in range(3)]
    if pf.n:
        wp.launch(sample_grid, tuple(shape), pf._inputs() + [wp.vec3(*lower), float(spacing), 0] + out, device=device)
    om_g, sp_g, c_g = (a.numpy() for a in out)

    def to_image(a):  # (nx, ny, nz) with one singleton axis -> (n_v, n_h)
        a = np.squeeze(a, axis=plane.normal)
        return a if plane.horizontal > plane.vertical else a.T

    return to_image(sp_g), to_image(om_g), to_image(c_g) >= 0.5


@dataclass
class SliceImage:
    figure: object  # the matplotlib Figure (width x height pixels)
    plot: tuple  # (x0, y0, x1, y1) pixels of the field (row 0 at the top of the picture)
    bar: tuple  # (x0, y0, x1, y1) pixels of the colour bar
    vmin: float
    vmax: float
    plane: Plane
    field: str

    def save(self, path):
        """Write the figure (PNG, or SVG by the extension) atomically; returns the path."""
        return save_figure(self.figure, path)


def slice_image(snap: dict, field="speed", width=1920, height=1080, cmap=None, vrange=None, device="cpu",
                normal=None, position=None, spacing=None) -> SliceImage:
    """The slice map of `field` ("speed" or "vorticity") as a matplotlib figure of width x height pixels: the field
    (equal scales on both axes; outside the fluid blank), axes in metres, a colour bar with its unit and a title with
    the scene, the time and the plane."""
    if field not in FIELDS:
        raise ConfigError(f"slice field must be one of {FIELDS}, got {field!r}")
    require_matplotlib("warp-sph render")
    width, height = int(width), int(height)
    if width < 64 or height < 48:
        raise ConfigError(f"--width/--height: slice images need at least 64x48 pixels, got {width}x{height}")
    dim = int(snap["dim"])
    plane = mid_plane(snap, normal, position)
    fs = font_size(height)
    em, pt = fs * DPI / 72.0, DPI / 72.0  # pixels per em, per point
    bw = max(6, width // 60)  # colour bar width
    # margins: tick marks and pads (3.5 pt each), tick labels (0.85 em, up to 5 characters), the axis label
    left, right = int(12 * pt + 4.4 * em), int(0.8 * em) + bw + int(12 * pt + 4.4 * em)
    top, bottom = int(4 * pt + 1.8 * em), int(12 * pt + 2.4 * em)
    box_w, box_h = width - left - right, height - top - bottom
    if box_w < 16 or box_h < 16:
        raise ConfigError(f"--width/--height {width}x{height}: too small for a slice image with its labels")
    ext_h, ext_v = plane.hi[0] - plane.lo[0], plane.hi[1] - plane.lo[1]
    ext_h, ext_v = max(ext_h, 1e-9), max(ext_v, 1e-9)
    px_per_m = min(box_w / ext_h, box_h / ext_v)  # equal scales on both axes
    pw, ph = max(1, int(ext_h * px_per_m)), max(1, int(ext_v * px_per_m))
    x0, y0 = left + (box_w - pw) // 2, top + (box_h - ph) // 2
    dx = float(snap["dx"])
    sp = float(spacing) if spacing is not None else max(1.0 / px_per_m, 0.25 * dx)
    speed, om, inside = sample_plane(snap, plane, sp, device)
    vals = speed if field == "speed" else om
    # pixel centres -> grid coordinates (bilinear), row 0 at the bottom (imshow origin "lower")
    gh = (np.arange(pw) + 0.5) / px_per_m / sp
    gv = (np.arange(ph) + 0.5) / px_per_m / sp
    w_in = _bilinear(inside.astype(np.float32), gv, gh)
    M = w_in >= 0.5
    V = _bilinear(np.where(inside, vals, 0.0), gv, gh) / np.maximum(w_in, 1e-6)  # no blending with outside nodes
    if vrange is not None:
        vmin, vmax = float(vrange[0]), float(vrange[1])
        if not (math.isfinite(vmin) and math.isfinite(vmax) and vmax > vmin):
            raise ConfigError(f"--range must be two finite numbers LO,HI with HI > LO, got {vrange!r}")
    elif field == "speed":
        vmin, vmax = 0.0, float(V[M].max()) if M.any() else 1.0
    else:
        m = float(np.percentile(np.abs(V[M]), 99.5)) if M.any() else 1.0
        vmin, vmax = -m, m
    if not vmax > vmin:
        vmax = vmin + 1.0
    reverse = field == "vorticity" and dim == 2  # 2D looks along -z: red (clockwise) is omega_z < 0
    cmap = cmap or ("viridis" if field == "speed" else "coolwarm")
    fig = new_figure(width, height)
    ax = fig.add_axes((x0 / width, 1.0 - (y0 + ph) / height, pw / width, ph / height))
    bx0 = x0 + pw + int(0.8 * em)
    cax = fig.add_axes((bx0 / width, 1.0 - (y0 + ph) / height, bw / width, ph / height))
    hn, vn = AXIS_NAMES[plane.horizontal], AXIS_NAMES[plane.vertical]
    where = f"{AXIS_NAMES[plane.normal]} = {plane.position:.4g} m" if dim == 3 else "x-y plane"
    label = "|u| [m/s]" if field == "speed" else rf"$\omega_{AXIS_NAMES[plane.normal]}$ [1/s]"
    plane_image(ax, np.where(M, V, np.nan), (plane.lo[0], plane.lo[0] + pw / px_per_m, plane.lo[1],
                                            plane.lo[1] + ph / px_per_m),
                mpl_cmap(cmap, reverse, NO_DATA), vmin, vmax, label, f"{hn} [m]", f"{vn} [m]", cax=cax, fontsize=fs)
    fig.suptitle(f"{snap.get('scene', '')}  t = {float(snap['time']):.4g} s  {where}", fontsize=fs,
                 y=1.0 - 0.4 * em / height, va="top")
    fig.canvas.draw()
    return SliceImage(fig, _pixels(ax, height), _pixels(cax, height), vmin, vmax, plane, field)


def _pixels(ax, height):
    """(x0, y0, x1, y1) pixels of an axes' box, row 0 at the top (after the figure is drawn)."""
    b = ax.get_window_extent()
    return (int(round(b.x0)), int(round(height - b.y1)), int(round(b.x1)), int(round(height - b.y0)))


def _bilinear(a, gy, gx):
    """a (ny, nx) sampled at fractional indices gy (rows) x gx (columns), clamped to the grid."""
    ny, nx = a.shape
    gy = np.clip(gy, 0.0, ny - 1.0)
    gx = np.clip(gx, 0.0, nx - 1.0)
    iy = np.minimum(gy.astype(np.int64), ny - 2)
    ix = np.minimum(gx.astype(np.int64), nx - 2)
    fy = (gy - iy)[:, None]
    fx = (gx - ix)[None, :]
    a00 = a[iy][:, ix]
    a01 = a[iy][:, ix + 1]
    a10 = a[iy + 1][:, ix]
    a11 = a[iy + 1][:, ix + 1]
    return (1 - fy) * ((1 - fx) * a00 + fx * a01) + fy * ((1 - fx) * a10 + fx * a11)
