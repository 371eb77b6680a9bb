"""Charts of the Da Vinci jet's time series from a run's summary.json, with matplotlib (the `charts`
extra: pip install "warp-sph[charts]").

    python benchmarks/studies/davinci_metrics_chart.py RUN/summary.json OUT.png

One panel per measure of scenes/davinci_jet.py metrics(), against the simulated time t [s]: jet penetration depth
[m], pool kinetic energy [J] and its share in the shear layers, Q-volume [m^3], mass imbalance, pool level drift [m].
Panels whose measure the summary lacks (older runs) are left out.  The file type follows OUT's extension (png, svg,
pdf).
"""
import argparse
import json
import math
import sys

COMMAND = "benchmarks/studies/davinci_metrics_chart.py"
PANELS = [  # (metrics key, axis label, scale to the label's unit)
    ("jet_penetration_depth", "jet penetration depth [m]", 1.0),
    ("pool_kinetic_energy", "pool kinetic energy [J]", 1.0),
    ("ke_fraction_shear_layers", "KE share in shear layers [-]", 1.0),
    ("q_volume", "volume with Q > 200 1/s$^2$ [m$^3$]", 1.0),
    ("mass_imbalance", "relative mass imbalance [-]", 1.0),
    ("pool_level_drift", "pool level drift [mm]", 1e3),
]


class ChartError(ValueError):
    pass


def load_series(path):
    """{key: (t list, value list)} of the PANELS keys present in summary.json's metrics (non-finite values kept as
    NaN, drawn as gaps)."""
    try:
        with open(path) as f:
            s = json.load(f)
    except (OSError, ValueError) as e:
        raise ChartError(f"SUMMARY {path}: cannot read it as JSON ({e})") from None
    rows = s.get("metrics") if isinstance(s, dict) else None
    if not isinstance(rows, list) or not rows:
        raise ChartError(f"SUMMARY {path}: no 'metrics' list (is it a warp-sph run's summary.json?)")
    out = {}
    for key, _, scale in PANELS:
        pts = [(float(r["time"]), _num(r.get(key)) * scale) for r in rows if isinstance(r, dict) and key in r]
        if pts:
            out[key] = ([p[0] for p in pts], [p[1] for p in pts])
    if not out:
        raise ChartError(f"SUMMARY {path}: none of {', '.join(k for k, _, _ in PANELS)} in its metrics "
                         "(a davinci_jet run's summary.json?)")
    return out, s.get("scene"), s.get("scene_info", {})


def _num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def draw(series, out_path, title=None):
    from warp_sph.render.figure import new_figure, save_figure

    keys = [k for k, _, _ in PANELS if k in series]
    labels = {k: lab for k, lab, _ in PANELS}
    ncol = 2 if len(keys) > 1 else 1
    nrow = (len(keys) + ncol - 1) // ncol
    fig = new_figure(round(120 * 6.0 * ncol), round(120 * 2.6 * nrow), COMMAND, 120)
    axes = fig.subplots(nrow, ncol, squeeze=False, sharex=True)
    for ax, key in zip(axes.ravel(), keys, strict=False):  # the grid may hold more axes
        t, v = series[key]
        ax.plot(t, v, "-o", ms=2.5, lw=1.2, color="tab:blue")
        ax.set_ylabel(labels[key])
        ax.grid(True, alpha=0.3)
    for ax in axes.ravel()[len(keys):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, out_path, 120)
    return keys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("summary", metavar="SUMMARY.json")
    ap.add_argument("out", metavar="OUT.png")
    a = ap.parse_args(argv)
    try:
        series, scene, info = load_series(a.summary)
    except ChartError as e:
        print(f"davinci_metrics_chart: {e}", file=sys.stderr)
        return 2
    from warp_sph.errors import ConfigError
    from warp_sph.render.figure import require_matplotlib

    try:
        require_matplotlib(COMMAND)
    except ConfigError as e:
        print(f"davinci_metrics_chart: {e}", file=sys.stderr)
        return 2
    title = f"{scene or 'run'}: H_J = {info['H_J']} m, U = {info['U']} m/s" if "H_J" in info and "U" in info else scene
    keys = draw(series, a.out, title)
    print(f"{a.out}: {len(keys)} panel(s): {', '.join(keys)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
