"""benchmarks/accuracy/chart.py (matplotlib; the benchmarks' charts): charts of known data read back from the PNG (size; each series' colour where its data
lies: log axes put 1, 10, 100 evenly apart, the y axis points up) and from the SVG (one group per series with one
marker per finite point, the Pareto front's points, text as text); without matplotlib a one-line ConfigError."""
import builtins
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import load_benchmark

import warp_sph as ws

_chart = load_benchmark("accuracy/chart.py")
PALETTE, line_chart, loglog_chart, series_id = _chart.PALETTE, _chart.line_chart, _chart.loglog_chart, _chart.series_id

mpimg = pytest.importorskip("matplotlib.image")
SVG = "{http://www.w3.org/2000/svg}"


def plot_box(img):
    """(r0, r1, c0, c1): the axes' frame, the rows and columns of the picture that are black over 40% of its size."""
    black = np.all(img[..., :3] < 0.05, axis=2)
    rows = np.nonzero(black.sum(axis=1) > 0.4 * img.shape[1])[0]
    cols = np.nonzero(black.sum(axis=0) > 0.4 * img.shape[0])[0]
    return rows.min(), rows.max(), cols.min(), cols.max()


def colour_pixels(img, rgb):
    """(rows, columns) of the pixels within 2.5/255 of colour rgb inside the axes' frame (not the legend)."""
    r0, r1, c0, c1 = plot_box(img)
    r, c = np.nonzero(np.all(np.abs(img[r0:r1, c0:c1, :3] - np.asarray(rgb)) < 2.5 / 255, axis=2))
    return r + r0, c + c0


def test_loglog_chart_places_series_where_the_data_says(tmp_path):
    nan = float("nan")
    # A: a decade-per-decade line from (1, 1) to (100, 1e-2); B: one point far right and low; a NaN point dropped
    series = [{"label": "A", "points": [(1.0, 1.0, "a1"), (10.0, 0.1, "a2"), (100.0, 0.01, "a3"), (5.0, nan, "x")]},
              {"label": "B 2^3", "points": [(1000.0, 1e-4, "b1"), (2000.0, 1.0, "b2")]}]
    png, svg = str(tmp_path / "c.png"), str(tmp_path / "c.svg")
    front = loglog_chart(series, "error vs wall time", "wall [s]", "error", png, svg, width=700, height=500,
                         note="points: resolution")
    assert front == [(0, 0), (0, 1), (0, 2), (1, 0)]  # (2000, 1) is dominated by (1000, 1e-4)
    img = mpimg.imread(png)
    assert img.shape[:2] == (500, 700)
    ra, ca = colour_pixels(img, PALETTE[0])
    rb, cb = colour_pixels(img, PALETTE[1])
    assert len(ra) > 100 and len(rb) > 50
    # A falls from the upper left to the lower right along a straight line in log-log (its marker and line pixels)
    assert np.corrcoef(ca, ra)[0, 1] > 0.95
    # B's first point lies right of all of A and below it
    assert np.median(cb) > ca.max() - 10 and rb.max() > ra.max()
    # log axes: A's points at x = 1, 10, 100 are evenly spaced in the picture: the line's horizontal extent splits
    # in two equal halves at the middle marker (A's colour column histogram is symmetric about its mean)
    assert abs(np.mean(ca) - 0.5 * (ca.min() + ca.max())) < 0.05 * (ca.max() - ca.min())
    root = ET.parse(svg).getroot()
    groups = {g.get("id"): g for g in root.iter(f"{SVG}g")}
    assert len(groups[series_id("A")].findall(f".//{SVG}use")) == 3  # the NaN point is not drawn
    assert len(groups[series_id("B 2^3")].findall(f".//{SVG}use")) == 2
    assert len(groups["pareto"].findall(f".//{SVG}use")) == 4
    text = open(svg).read()
    assert "error vs wall time" in text and "points: resolution" in text and "a2" in text


def test_line_chart_linear_axes_from_zero(tmp_path):
    t = np.linspace(0.0, 10.0, 200)
    series = [{"label": "rising", "points": [(x, 2.0 * x + 1.0, "") for x in t]},
              {"label": "peak", "points": [(5.0, 30.0, "5, 30")]}]
    png = str(tmp_path / "l.png")
    assert line_chart(series, "linear", "t", "y", png, None, width=640, height=480) == []
    img = mpimg.imread(png)
    assert img.shape[:2] == (480, 640)
    r, c = colour_pixels(img, PALETTE[0])
    assert len(r) > 300 and np.corrcoef(c, r)[0, 1] < -0.99  # a straight line rising to the right
    # linear axes with y from 0: the line from y = 1 to 21 stays in the lower part, the peak at 30 lies above it
    rp, cp = colour_pixels(img, PALETTE[1])
    assert len(rp) > 10 and rp.max() < r.min()
    assert abs(np.mean(cp) - 0.5 * (c.min() + c.max())) < 5  # x = 5: the middle of 0..10
    assert not (tmp_path / "l.svg").exists()


def test_missing_matplotlib_is_one_line_config_error(tmp_path, monkeypatch):
    real = builtins.__import__

    def no_mpl(name, *a, **k):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError("No module named 'matplotlib'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_mpl)
    with pytest.raises(ws.ConfigError) as e:
        loglog_chart([{"label": "A", "points": [(1.0, 1.0, "")]}], "t", "x", "y", str(tmp_path / "a.png"),
                     command="warp-sph bench accuracy")
    assert str(e.value) == "warp-sph bench accuracy needs matplotlib: pip install 'warp-sph[charts]'"
    assert not (tmp_path / "a.png").exists()


def test_rayleigh_taylor_picture_heavy_above_light(tmp_path):
    """benchmarks/accuracy/rayleigh_taylor.py's interface picture (matplotlib scatter of squares): heavy fluid (dark blue) in
    the upper half of the box, light (orange) in the lower, at the requested pixels per metre, equal scales."""
    import importlib.util
    import os

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    spec = importlib.util.spec_from_file_location("rt_bench", os.path.join(root, "benchmarks", "accuracy", "rayleigh_taylor.py"))
    rt = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rt)
    L, n = 0.5, 20
    dx = L / n
    g = (np.arange(n) + 0.5) * dx
    X, Y = np.meshgrid(g, (np.arange(2 * n) + 0.5) * dx, indexing="ij")
    x = np.stack([X.ravel(), Y.ravel()], axis=1)
    heavy = x[:, 1] > L
    path = rt.interface_picture(x, heavy, L, dx, "t sqrt(g/L) = 1", str(tmp_path / "rt.png"), 400.0)
    img = mpimg.imread(path)
    assert img.shape[:2] == (int(2 * L * 400) + 45 + 30, int(L * 400) + 60 + 20)
    rh, ch = colour_pixels(img, rt.HEAVY)
    rl, cl = colour_pixels(img, rt.LIGHT)
    # the particles' squares tile the box: each fluid fills its half (200 x 200 px), the heavy one above
    assert abs(len(rh) - 200 * 200) < 0.05 * 200 * 200 and abs(len(rl) - 200 * 200) < 0.05 * 200 * 200
    assert rh.max() < rl.min() + 2 and abs(ch.mean() - cl.mean()) < 2
