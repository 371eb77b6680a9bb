"""Style `leonardo` (seed Fig. 9): a pen-and-ink drawing on sepia paper, made from the ray caster's G-buffer.

    paper      sepia base colour with a low-frequency mottle (seeded, so frames do not flicker)
    lines      silhouettes (part changes, depth jumps) and creases (normal turns > CREASE_DEG between neighbours)
    hatching   diagonal strokes where the Lambert tone is below 3/4, cross-hatching below 0.45, stroke width
               growing with darkness
    circles    air particles as small ink rings (Warp kernel, atomic adds into an ink buffer): those at or above
               the first surface the camera sees, fading to nothing `fade` below it: on a top view of the pool,
               where the bubbles reach the surface and burst
"""
from __future__ import annotations

import math

import numpy as np
import warp as wp

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})

PAPER = (0.91, 0.84, 0.68)
INK = (0.29, 0.17, 0.08)
CREASE_DEG = 35.0


@wp.kernel
def ink_rings(cx: wp.array(dtype=float), cy: wp.array(dtype=float), rad: wp.array(dtype=float),
              weight: wp.array(dtype=float), line_w: float, width: int, height: int, ink: wp.array(dtype=float)):
    # one particle: add `weight` to the pixels whose centre lies within line_w / 2 of its circle of radius rad [px]
    i = wp.tid()
    r = rad[i]
    reach = r + line_w
    x0 = wp.max(0, int(wp.floor(cx[i] - reach)))
    x1 = wp.min(width - 1, int(wp.ceil(cx[i] + reach)))
    y0 = wp.max(0, int(wp.floor(cy[i] - reach)))
    y1 = wp.min(height - 1, int(wp.ceil(cy[i] + reach)))
    for y in range(y0, y1 + 1):
        for x in range(x0, x1 + 1):
            dx = float(x) + 0.5 - cx[i]
            dy = float(y) + 0.5 - cy[i]
            d = wp.sqrt(dx * dx + dy * dy)
            cover = wp.clamp(0.5 * line_w + 0.5 - wp.abs(d - r), 0.0, 1.0)  # 1 px antialiased ring
            if cover > 0.0:
                wp.atomic_add(ink, y * width + x, weight[i] * cover)


def paper(width, height, seed=0):
    """(H, W, 3) sepia paper: base colour times (1 + 3 % low-frequency mottle), slightly darker towards the edges."""
    rng = np.random.default_rng(seed)
    coarse = rng.standard_normal((9, 16))
    ys = np.linspace(0, coarse.shape[0] - 1, height)
    xs = np.linspace(0, coarse.shape[1] - 1, width)
    iy, ix = np.minimum(ys.astype(int), coarse.shape[0] - 2), np.minimum(xs.astype(int), coarse.shape[1] - 2)
    fy, fx = (ys - iy)[:, None], (xs - ix)[None, :]
    n = ((1 - fy) * ((1 - fx) * coarse[iy][:, ix] + fx * coarse[iy][:, ix + 1])
         + fy * ((1 - fx) * coarse[iy + 1][:, ix] + fx * coarse[iy + 1][:, ix + 1]))
    u = (np.arange(width) + 0.5) / width - 0.5
    v = (np.arange(height) + 0.5) / height - 0.5
    vignette = 1.0 - 0.12 * (u[None, :] ** 2 + v[:, None] ** 2)
    return (np.asarray(PAPER, np.float32) * (1.0 + 0.03 * n * vignette)[..., None] * vignette[..., None]).astype(
        np.float32)


def edge_lines(frame, pixel_size, scale=1):
    """Line coverage in [0, 1]: silhouettes (part change or depth jump > 3 pixel sizes + 2 % of the depth) and
    creases (angle between neighbouring normals > CREASE_DEG), thickened to `scale` pixels."""
    part, depth, nrm = frame.part, frame.depth, frame.normal
    H, W = part.shape
    d = np.where(np.isfinite(depth), depth, 1e30)
    lines = np.zeros((H, W), bool)
    cos_c = math.cos(math.radians(CREASE_DEG))
    px = np.broadcast_to(np.asarray(pixel_size, np.float64), (H, W))
    for sl_a, sl_b in (((slice(None), slice(0, -1)), (slice(None), slice(1, None))),
                       ((slice(0, -1), slice(None)), (slice(1, None), slice(None)))):
        pa, pb = part[sl_a], part[sl_b]
        jump = np.abs(d[sl_a] - d[sl_b]) > 3.0 * px[sl_a] + 0.02 * np.minimum(d[sl_a], d[sl_b])
        both = (pa >= 0) & (pb >= 0)
        crease = both & (np.einsum("ijk,ijk->ij", nrm[sl_a], nrm[sl_b]) < cos_c)
        e = (pa != pb) | (both & jump) | crease
        lines[sl_a] |= e
    for _ in range(max(0, int(scale) - 1)):  # dilate by one pixel per extra scale step
        grow = lines.copy()
        grow[1:] |= lines[:-1]
        grow[:, 1:] |= lines[:, :-1]
        lines = grow
    return lines.astype(np.float32)


def hatching(frame, ambient=0.3, period=6, parts=None):
    """Hatch coverage in [0, 1] from the Lambert tone t = ambient + (1 - ambient) shade of the surfaces (of the
    mesh parts `parts` only, if given): 45-degree strokes where t < 0.75, -45-degree strokes too where t < 0.45;
    stroke width ~ darkness."""
    H, W = frame.part.shape
    tone = ambient + (1.0 - ambient) * np.clip(frame.shade, 0.0, 1.0)
    y, x = np.mgrid[0:H, 0:W]
    p = max(3, int(period))
    w1 = np.clip((0.75 - tone) / 0.75, 0.0, 1.0) * 0.6 * p
    w2 = np.clip((0.45 - tone) / 0.45, 0.0, 1.0) * 0.6 * p
    h1 = ((x + y) % p) < w1
    h2 = ((x - y) % p) < w2
    where = frame.part >= 0 if parts is None else np.isin(frame.part, list(parts))
    return ((h1 | h2) & where).astype(np.float32)


def ink_circles(camera, width, height, centres, radii, frame, fade, device="cpu", line_w=1.0):
    """Ink coverage (H, W) of particles drawn as rings: radius = the projected particle radius (at least 1.5 px),
    weight 1 at or above the first surface hit at their pixel, falling linearly to 0 at `fade` [m] below it."""
    ink = wp.zeros(width * height, dtype=float, device=device)
    if len(centres):
        px, py, z = camera.project(centres, width, height)
        ok = np.isfinite(px) & (z > 0) & (px > -50) & (px < width + 50) & (py > -50) & (py < height + 50)
        ix = np.clip(px.astype(np.int64), 0, width - 1)
        iy = np.clip(py.astype(np.int64), 0, height - 1)
        d_surf = frame.depth[iy, ix]
        # the G-buffer holds the distance along the ray: the view-axis depth for an orthographic camera
        d_self = z if camera.ortho_height > 0 else np.linalg.norm(
            np.asarray(centres, np.float64) - np.asarray(camera.eye, np.float64), axis=1)
        below = np.where(np.isfinite(d_surf), d_self - d_surf, -np.inf)
        w = np.clip(1.0 - below / max(fade, 1e-12), 0.0, 1.0)
        ok &= w > 0
        r_px = np.maximum(np.asarray(radii, np.float64) / camera.pixel_scale(z, height), 1.5)
        sel = np.nonzero(ok)[0]
        if len(sel):
            a = lambda v: wp.array(np.ascontiguousarray(v[sel], np.float32), dtype=float, device=device)  # noqa
            r_px = np.broadcast_to(r_px, px.shape)
            wp.launch(ink_rings, len(sel), [a(px), a(py), a(r_px), a(w), float(line_w), width, height, ink],
                      device=device)
    return np.clip(ink.numpy().reshape(height, width), 0.0, 1.0)


def stylise(frame, pixel_size, scale=1, extra_ink=None, ambient=0.3, seed=0, hatch_parts=None):
    """The drawing (H, W, 3): paper, then ink = max(lines, 0.5 hatching (of hatch_parts, default all), extra_ink
    (circles, context lines))."""
    H, W = frame.part.shape
    img = paper(W, H, seed)
    ink = np.maximum(edge_lines(frame, pixel_size, scale),
                     0.5 * hatching(frame, ambient, 5 * scale + 1, hatch_parts))
    if extra_ink is not None:
        ink = np.maximum(ink, extra_ink)
    ink = ink[..., None]
    return (img * (1.0 - ink) + np.asarray(INK, np.float32) * ink).astype(np.float32)
