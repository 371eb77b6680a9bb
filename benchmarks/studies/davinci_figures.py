"""The seed's Fig. 2 / Fig. 3 slices of the Da Vinci jet from a thin-slab HDF5 file written by
benchmarks/gpu/slab.py: the vorticity normal to the slab (red clockwise, blue anticlockwise) and the speed |u| on the
mid plane, drawn with matplotlib (the `charts` extra).

    python benchmarks/studies/davinci_figures.py SLAB.h5 --out DIR [--cell M] [--omega-max W] [--speed-max U]

The slab's particles are binned on the plane in square cells (default: the particle spacing dx) and averaged per
cell (empty cells blank); x to the right, z up for the default y slab (the seed's z-x view), equal aspect.  Which
way is clockwise: seen with the horizontal axis a to the right and the vertical b up, the viewer looks along
-(a x b); a rotation is clockwise there when omega . (a x b) < 0.  For the y slab (a = x, b = z, a x b = -y) that is
omega_y > 0: red = omega_y > 0.  Writes DIR/vorticity_t<time>.png and DIR/speed_t<time>.png, and where the slab
carries the FTLE (`warp-sph post RUN --ftle T` before cutting the slab) DIR/ftle_t<time>.png (or ftle_backward_...).
"""
import argparse
import os
import sys

import numpy as np

from warp_sph import Kind

AXES = {"x": 0, "y": 1, "z": 2}
PLANE = {0: (1, 2), 1: (0, 2), 2: (0, 1)}  # slab normal -> (horizontal, vertical) axes
NAMES = "xyz"
DPI = 100
COMMAND = "benchmarks/studies/davinci_figures.py"


class FigureError(ValueError):
    pass


def read_slab(path):
    """dict of the slab's fluid particles: x (N, 3), v (N, 3), vorticity (N, 3), and time, dx, axis, at, half_width."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            a = dict(f.attrs)
            d = {k: f[k][()] for k in ("x_full", "v", "vorticity", "kind", "ftle", "ftle_backward") if k in f}
    except OSError as e:
        raise FigureError(f"SLAB {path}: cannot read it ({e})") from None
    missing = [k for k in ("x_full", "v", "vorticity") if k not in d]
    if missing:
        raise FigureError(f"SLAB {path}: lacks dataset(s) {', '.join(missing)} (write it with benchmarks/gpu/slab.py "
                          "from a snapshot that has them)")
    axis = a.get("slab_axis", "y")
    axis = axis.decode() if isinstance(axis, bytes) else str(axis)
    if axis not in AXES:
        raise FigureError(f"SLAB {path}: slab_axis {axis!r} is not x, y or z")
    fluid = d["kind"] == Kind.FLUID if "kind" in d else np.ones(len(d["x_full"]), bool)
    v = np.asarray(d["v"], np.float64)[fluid]
    v3 = np.concatenate([v, np.zeros((len(v), 3 - v.shape[1]))], axis=1)
    return {"x": np.asarray(d["x_full"], np.float64)[fluid], "v": v3,
            "vorticity": np.asarray(d["vorticity"], np.float64)[fluid], "time": float(a.get("time", np.nan)),
            "dx": float(a["dx"]), "axis": AXES[axis], "at": float(a.get("slab_at", np.nan)),
            "half_width": float(a.get("slab_half_width", np.nan)),
            **{k: np.asarray(d[k], np.float64)[fluid] for k in ("ftle", "ftle_backward") if k in d}}


def clockwise_vorticity(omega, axis):
    """-omega . (a x b) for the plane (a right, b up) of a slab normal to `axis`: > 0 clockwise as drawn."""
    h, w = PLANE[axis]
    n = np.cross(np.eye(3)[h], np.eye(3)[w])
    return -(omega @ n)


def bin_plane(x, values, axis, cell):
    """Cell means of `values` (N,) on the slab's plane: (image (n_b, n_a) with NaN in empty cells, extent)."""
    h, w = PLANE[axis]
    lo = np.floor(np.array([x[:, h].min(), x[:, w].min()]) / cell) * cell
    idx = np.floor((np.stack([x[:, h], x[:, w]], axis=1) - lo) / cell).astype(np.int64)
    na, nb = idx[:, 0].max() + 1, idx[:, 1].max() + 1
    flat = idx[:, 1] * na + idx[:, 0]
    s = np.bincount(flat, weights=values, minlength=na * nb)
    c = np.bincount(flat, minlength=na * nb)
    img = np.full(na * nb, np.nan)
    img[c > 0] = s[c > 0] / c[c > 0]
    return img.reshape(nb, na), (lo[0], lo[0] + na * cell, lo[1], lo[1] + nb * cell)


def _figure(img, extent, cmap, vmin, vmax, label, title, axis, path, width_px):
    """One plane figure (render/figure.py plane_image, as the slice view of `warp-sph render`): empty cells blank."""
    import matplotlib

    from warp_sph.render.figure import new_figure, plane_image, save_figure

    h, w = PLANE[axis]
    ratio = (extent[3] - extent[2]) / max(extent[1] - extent[0], 1e-12)
    wi = width_px / DPI
    fig = new_figure(width_px, round(DPI * max(2.0, 0.8 * wi * ratio + 1.2)), COMMAND, DPI)
    ax = fig.add_subplot()
    plane_image(ax, img, extent, matplotlib.colormaps[cmap].with_extremes(bad="white"), vmin, vmax, label,
                f"{NAMES[h]} [m]", f"{NAMES[w]} [m]", title)
    fig.tight_layout()
    return save_figure(fig, path, DPI)


def draw_slab(slab, out_dir, cell=None, omega_max=None, speed_max=None, width_px=1200):
    """Write the vorticity and speed figures of a read_slab dict; returns their paths."""
    if len(slab["x"]) == 0:
        raise FigureError("the slab holds no fluid particles")
    cell = slab["dx"] if cell is None else float(cell)
    if not cell > 0:
        raise FigureError(f"--cell must be a positive length [m], got {cell!r}")
    if not (isinstance(width_px, int) and width_px >= 200):
        raise FigureError(f"--width must be at least 200 px, got {width_px!r}")
    ax = slab["axis"]
    n = NAMES[ax]
    os.makedirs(out_dir, exist_ok=True)
    t = slab["time"]
    where = f"|{n} - {slab['at']:.3g}| < {slab['half_width']:.2g} m"
    om = clockwise_vorticity(slab["vorticity"], ax)
    img, ext = bin_plane(slab["x"], om, ax, cell)
    wmax = float(np.nanpercentile(np.abs(img), 99)) if omega_max is None else float(omega_max)
    wmax = wmax if wmax > 0 else 1.0
    comp = r"$\omega_y$" if ax == 1 else rf"$-\omega_{n}$"  # clockwise-positive: +omega_y for the y slab, -omega_x / -omega_z else
    p1 = _figure(img, ext, "RdBu_r", -wmax, wmax, f"{comp} [1/s] (red clockwise, blue anticlockwise)",
                 f"t = {t:.3f} s: vorticity, {where}", ax, os.path.join(out_dir, f"vorticity_t{t:.3f}.png"), width_px)
    sp = np.linalg.norm(slab["v"], axis=1)
    img, ext = bin_plane(slab["x"], sp, ax, cell)
    umax = float(np.nanmax(img)) if speed_max is None else float(speed_max)
    p2 = _figure(img, ext, "viridis", 0.0, umax if umax > 0 else 1.0, "|u| [m/s]", f"t = {t:.3f} s: speed, {where}",
                 ax, os.path.join(out_dir, f"speed_t{t:.3f}.png"), width_px)
    paths = [p1, p2]
    for key in ("ftle", "ftle_backward"):
        if key in slab and np.isfinite(slab[key]).any():
            ok = np.isfinite(slab[key])
            img, ext = bin_plane(slab["x"][ok], slab[key][ok], ax, cell)
            smax = float(np.nanpercentile(img, 99))
            paths.append(_figure(img, ext, "magma", 0.0, smax if smax > 0 else 1.0, "σ [1/s]",
                                 f"t = {t:.3f} s: {'backward ' if key != 'ftle' else ''}FTLE, {where}", ax,
                                 os.path.join(out_dir, f"{key}_t{t:.3f}.png"), width_px))
    return paths


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("slab", metavar="SLAB.h5")
    ap.add_argument("--out", default=".", metavar="DIR")
    ap.add_argument("--cell", type=float, help="bin size [m] (default: the run's dx)")
    ap.add_argument("--omega-max", type=float, help="colour range +-W [1/s] (default: 99th percentile of |omega|)")
    ap.add_argument("--speed-max", type=float, help="colour range 0..U [m/s] (default: the largest cell mean)")
    ap.add_argument("--width", type=int, default=1200, help="image width [px] (default 1200)")
    a = ap.parse_args(argv)
    from warp_sph.errors import ConfigError
    from warp_sph.render.figure import require_matplotlib

    try:
        require_matplotlib(COMMAND)
    except ConfigError as e:
        print(f"davinci_figures: {e}", file=sys.stderr)
        return 2
    try:
        paths = draw_slab(read_slab(a.slab), a.out, a.cell, a.omega_max, a.speed_max, a.width)
    except FigureError as e:
        print(f"davinci_figures: {e}", file=sys.stderr)
        return 2
    for p in paths:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
