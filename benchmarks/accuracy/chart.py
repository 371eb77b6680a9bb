"""Line charts and log-log charts as PNG and SVG (vector) with matplotlib (render/figure.py, the `charts` extra): one
line per series, points labelled, and on log-log charts the Pareto front (the non-dominated points of all series, both
axes minimised) as a dashed grey line with ringed points.  Used by benchmarks/accuracy/accuracy.py and benchmarks/accuracy/tgv3d.py.

In the SVG each series is the group ``<g id="series-LABEL">`` (its line, and one ``<use>`` per marked point) and the
front ``<g id="pareto">``; text stays text."""
from __future__ import annotations

import re

import numpy as np

from warp_sph.render.figure import new_figure, save_figure

PALETTE = [(0.12, 0.47, 0.71), (0.84, 0.15, 0.16), (0.17, 0.63, 0.17), (1.0, 0.5, 0.05), (0.58, 0.40, 0.74),
           (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.5, 0.5, 0.5)]
FRONT = "#777777"
MARKED_POINTS = 40  # series of more points are drawn as curves without markers


def pareto_front(points):
    """Indices of the non-dominated points of [(x, y), ...] (minimise both), sorted by x.  Non-finite points are
    never on the front."""
    idx = [i for i, (x, y) in enumerate(points) if np.isfinite(x) and np.isfinite(y)]
    front = []
    for i in idx:
        xi, yi = points[i]
        dominated = any(points[j][0] <= xi and points[j][1] <= yi and (points[j][0] < xi or points[j][1] < yi)
                        for j in idx if j != i)
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def series_id(label) -> str:
    """The SVG id of a series' group: ``series-`` and its label (characters other than letters, digits, ``.-_`` as
    ``_``)."""
    return "series-" + re.sub(r"[^A-Za-z0-9_.-]", "_", str(label))


def _finite(series, log=True):
    return [(x, y, lab) for x, y, lab in series["points"]
            if np.isfinite(x) and np.isfinite(y) and (not log or (x > 0 and y > 0))]


def line_chart(series, title, xlabel, ylabel, png_path=None, svg_path=None, width=900, height=620, note=None,
               command="this benchmark"):
    """Linear axes (y from 0), no Pareto front: curves (point labels "" for none), e.g. dissipation against time."""
    return loglog_chart(series, title, xlabel, ylabel, png_path, svg_path, width, height, note, log=False,
                        command=command)


def loglog_chart(series, title, xlabel, ylabel, png_path=None, svg_path=None, width=900, height=620, note=None,
                 log=True, command="this benchmark"):
    """series: [{"label": str, "points": [(x, y, point_label), ...]}]; a Pareto front over all points is marked.
    Writes the PNG (width x height pixels) and/or SVG (atomically) and returns the front as
    [(series index, point index among the series' finite points)]."""
    fin = [_finite(s, log) for s in series]
    flat = [(s, k, p) for s, pts in enumerate(fin) for k, p in enumerate(pts)]
    front = [(flat[i][0], flat[i][1]) for i in pareto_front([(p[0], p[1]) for _, _, p in flat])] if log else []
    fig = new_figure(width, height, command)
    legend_w = min(230, width // 3)  # pixels right of the plot: legend and note
    ax = fig.add_axes((80 / width, 60 / height, (width - 80 - legend_w) / width, (height - 60 - 45) / height))
    if log:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="major", color="#dddddd", lw=0.8)
        ax.grid(True, which="minor", color="#f0f0f0", lw=0.6)
    else:
        ax.grid(True, color="#dddddd", lw=0.8)
    ax.set_axisbelow(True)
    if front:
        fx = [fin[s][k][0] for s, k in front]
        fy = [fin[s][k][1] for s, k in front]
        ax.plot(fx, fy, ls=(0, (6, 5)), lw=2, color=FRONT, marker="o", ms=14, mfc="none", mec=FRONT, mew=1.5,
                label="Pareto front", gid="pareto", zorder=1)
    for s, (ser, pts) in enumerate(zip(series, fin, strict=True)):
        col = PALETTE[s % len(PALETTE)]
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        marked = len(pts) <= MARKED_POINTS
        ax.plot(xs, ys, "-", lw=2, color=col, marker="o" if marked else None, ms=6, label=ser["label"],
                gid=series_id(ser["label"]), zorder=2)
        for x, y, lab in pts:
            if str(lab):
                ax.annotate(str(lab), (x, y), xytext=(5, 5), textcoords="offset points", fontsize=8, color=col)
    if not log:
        lo, hi = ax.get_ylim()
        ax.set_ylim(min(0.0, lo), hi)
    ax.set_title(title, fontsize=13)
    ax.set_xlabel(xlabel, fontsize=11)
    ax.set_ylabel(ylabel, fontsize=11)
    if series or front:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=9, frameon=False, borderaxespad=0)
    if note:
        fig.text(1.0 - (legend_w - 16) / width, 0.5, note, ha="left", va="top", fontsize=8, color=FRONT)
    for path in (png_path, svg_path):
        if path:
            save_figure(fig, path)
    return front
