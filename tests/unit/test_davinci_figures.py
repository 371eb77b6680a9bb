"""benchmarks/studies/davinci_metrics_chart.py and benchmarks/studies/davinci_figures.py on synthetic inputs whose picture
is known: the images are read back and checked for size, panels and where red and blue lie.  Skipped without
matplotlib (the `charts` extra)."""
import importlib.util
import json
import os

import numpy as np
import pytest

mpl = pytest.importorskip("matplotlib")
from matplotlib import image as mpimg  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def load(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(ROOT, "benchmarks", "studies", f"{name}.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def red_blue(img):
    rgb = img[..., :3]
    red = (rgb[..., 0] > rgb[..., 2] + 0.2) & (rgb[..., 0] > rgb[..., 1] + 0.2)  # RdBu's dark red end (0.40, 0, 0.12)
    blue = (rgb[..., 2] > rgb[..., 0] + 0.2) & (rgb[..., 2] > rgb[..., 1] + 0.1)  # its dark blue end (0.02, 0.19, 0.38)
    return red, blue


# ---------------------------------------------------------------- metrics chart
def test_metrics_chart_from_summary(tmp_path):
    ch = load("davinci_metrics_chart")
    t = np.linspace(0.0, 1.0, 11)
    rows = [{"time": float(ti), "jet_penetration_depth": float(-0.5 + ti), "pool_kinetic_energy": float(10 * ti),
             "ke_fraction_shear_layers": (float("nan") if ti == 0 else 0.3), "q_volume": float(0.01 * ti),
             "mass_imbalance": 1e-7, "pool_level_drift": 0.001 * ti} for ti in t]
    summ = tmp_path / "summary.json"
    summ.write_text(json.dumps({"scene": "davinci_jet", "scene_info": {"H_J": 0.4, "U": 1.5}, "metrics": rows}))
    out = tmp_path / "chart.png"
    assert ch.main([str(summ), str(out)]) == 0
    img = mpimg.imread(str(out))
    # 6 panels, 2 columns x 3 rows of 6 x 2.6 inches at 120 dpi
    assert img.shape[:2] == (round(3 * 2.6 * 120), 2 * 6 * 120)
    series, _, _ = ch.load_series(str(summ))
    assert list(series) == [k for k, _, _ in ch.PANELS]
    assert series["pool_level_drift"][1][-1] == pytest.approx(1.0)  # mm
    # a summary with only two of the measures: two panels, one row
    summ2 = tmp_path / "s2.json"
    summ2.write_text(json.dumps({"metrics": [{"time": 0.0, "q_volume": 0.0, "mass_imbalance": 0.0},
                                             {"time": 0.1, "q_volume": 1.0, "mass_imbalance": 0.0}]}))
    assert ch.main([str(summ2), str(tmp_path / "c2.png")]) == 0
    assert mpimg.imread(str(tmp_path / "c2.png")).shape[:2] == (round(2.6 * 120), 2 * 6 * 120)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"metrics": [{"time": 0.0, "other": 1}]}))
    assert ch.main([str(bad), str(tmp_path / "c3.png")]) == 2
    assert ch.main([str(tmp_path / "missing.json"), str(tmp_path / "c3.png")]) == 2
    assert not (tmp_path / "c3.png").exists()


# ---------------------------------------------------------------- slab figures
def write_slab(path, dx=0.02):
    """A y slab of a 1 m (x) x 0.5 m (z) sheet: omega_y = +10 1/s for x < 0.5 (clockwise as drawn, red), -10 for
    x > 0.5 (blue); u = (z, 0, 0) m/s (|u| grows upwards); plus a wall particle with omega_y = -100 that must not be
    drawn."""
    import h5py

    gx, gz = np.meshgrid((np.arange(50) + 0.5) * dx, (np.arange(25) + 0.5) * dx, indexing="ij")
    n = gx.size
    x = np.stack([gx.ravel(), np.full(n, 1.6), gz.ravel()], axis=1)
    om = np.zeros((n, 3))
    om[:, 1] = np.where(x[:, 0] < 0.5, 10.0, -10.0)
    v = np.stack([x[:, 2], np.zeros(n), np.zeros(n)], axis=1)
    kind = np.zeros(n, np.int32)
    x = np.concatenate([x, [[0.25, 1.6, 0.25]]])
    om = np.concatenate([om, [[0.0, -100.0, 0.0]]])
    v = np.concatenate([v, [[0.0, 0.0, 0.0]]])
    kind = np.concatenate([kind, [1]])
    with h5py.File(path, "w") as f:
        f.attrs.update({"time": 0.3, "dx": dx, "h": 1.5 * dx, "slab_axis": "y", "slab_at": 1.6,
                        "slab_half_width": 0.06})
        f["x_full"] = x.astype(np.float32)
        f["v"] = v.astype(np.float32)
        f["vorticity"] = om.astype(np.float32)
        f["kind"] = kind
        ftle = np.where(np.abs(x[:, 2] - 0.25) < 0.03, 2.0, 0.1)  # a bright horizontal band at z = 0.25 m
        ftle[:10] = np.nan  # undefined for some (left out of the cell means)
        f["ftle"] = ftle.astype(np.float32)


def test_slab_figures_red_clockwise_blue_anticlockwise(tmp_path):
    fg = load("davinci_figures")
    slab = tmp_path / "slab.h5"
    write_slab(slab)
    out = tmp_path / "figs"
    assert fg.main([str(slab), "--out", str(out), "--width", "900"]) == 0
    vort = mpimg.imread(str(out / "vorticity_t0.300.png"))
    assert vort.shape[1] == 900
    red, blue = red_blue(vort)
    assert red.sum() > 1000 and blue.sum() > 1000
    # the two halves of the sheet: every red column left of every blue one, and each about half the plot; the
    # colour bar (red at its top, blue at its bottom) is the only place where a column holds both: left out
    both = red.any(axis=0) & blue.any(axis=0)
    cols_r = np.nonzero(red.any(axis=0) & ~both)[0]
    cols_b = np.nonzero(blue.any(axis=0) & ~both)[0]
    print(f"slab figure: red columns {cols_r.min()}-{cols_r.max()}, blue {cols_b.min()}-{cols_b.max()}, bar {np.nonzero(both)[0].min()}-")
    assert cols_r.max() < cols_b.min()
    assert abs(len(cols_r) - len(cols_b)) <= 2 and len(cols_r) > 200
    # the wall particle (omega_y = -100 at x = z = 0.25, a cell mean of -45 if it were kept) is not read
    sl = fg.read_slab(str(slab))
    assert len(sl["x"]) == 1250
    img, _ = fg.bin_plane(sl["x"], fg.clockwise_vorticity(sl["vorticity"], 1), 1, 0.02)
    assert np.all(img[:, :25] == 10.0) and np.all(img[:, 25:] == -10.0)
    # the clockwise sign: a sheet rotating clockwise as drawn (x right, z up) has omega_y > 0
    assert fg.clockwise_vorticity(np.array([[0.0, 1.0, 0.0]]), 1)[0] > 0
    speed = mpimg.imread(str(out / "speed_t0.300.png"))
    assert speed.shape[1] == 900
    # the FTLE figure: the band at z = 0.25 m (bright in magma) across the whole width, the rest dark
    ft = mpimg.imread(str(out / "ftle_t0.300.png"))[..., :3].mean(axis=2)
    plot = ft[:, cols_r.min() + 2:cols_b.max() - 2]
    bright = np.nonzero((plot > 0.7).all(axis=1))[0]
    dark = np.nonzero((plot < 0.1).all(axis=1))[0]
    assert len(bright) > 0 and len(dark) > 50
    z_rows = np.nonzero((plot < 0.1).any(axis=1) | (plot > 0.7).any(axis=1))[0]  # the plot's rows
    mid = 0.5 * (z_rows.min() + z_rows.max())
    assert abs(np.mean(bright) - mid) < 0.1 * (z_rows.max() - z_rows.min())  # z = 0.25: the middle of 0..0.5
    # binned means: 50 x 25 cells, the wall particle left out (its omega would colour a cell dark blue on the red side)
    img, ext = fg.bin_plane(fg.read_slab(str(slab))["x"], np.ones(1250), 1, 0.02)
    assert img.shape == (25, 50) and np.all(img == 1.0)
    assert ext == pytest.approx((0.0, 1.0, 0.0, 0.5))
    with pytest.raises(fg.FigureError, match="cell"):
        fg.draw_slab(fg.read_slab(str(slab)), str(out), cell=-1.0)


def test_slab_figures_reject_a_file_without_vorticity(tmp_path):
    import h5py

    fg = load("davinci_figures")
    p = tmp_path / "s.h5"
    with h5py.File(p, "w") as f:
        f.attrs["dx"] = 0.02
        f["x_full"] = np.zeros((3, 3), np.float32)
        f["v"] = np.zeros((3, 3), np.float32)
    assert fg.main([str(p), "--out", str(tmp_path)]) == 2
