"""Chart of the laminar-start ladder of the 3D Taylor-Green vortex (docs/validation.md#tgv3d-laminar): eps(t) per
interval of each run against the DNS level nu <|omega|^2>(0) = 0.75 / Re, with the factor-2 band.

    python benchmarks/accuracy/tgv3d_laminar_chart.py [benchmarks/results/tgv3d_laminar_cpu.json] [--out PREFIX]

The JSON holds one entry per run: {"label", "resolution", "t": interval edges, "eps": one value per interval}; the runs
are benchmarks/accuracy/tgv3d.py's run_one with the Model overrides named in the label (CPU, 2026-12-22)."""
import argparse
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

EPS0_DNS = 0.75 / 1600.0  # nu <|omega|^2> at t = 0 (the DNS rises slowly from it over t <= 2)
HERE = os.path.dirname(os.path.abspath(__file__))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", nargs="?", default=os.path.join(HERE, "..", "results", "tgv3d_laminar_cpu.json"))
    ap.add_argument("--out", default=os.path.join(HERE, "..", "results", "tgv3d_laminar_cpu"))
    a = ap.parse_args(argv)
    runs = json.load(open(a.data))["runs"]
    fig, ax = plt.subplots(figsize=(11, 5))
    for r in runs:
        ax.stairs(r["eps"], r["t"], label=f"{r['resolution']}$^3$ {r['label']}", linewidth=1.6, baseline=None)
    ax.axhline(EPS0_DNS, color="k", linewidth=1.0, label=r"DNS $\nu\langle|\omega|^2\rangle(0)$")
    ax.axhspan(EPS0_DNS / 2, 2 * EPS0_DNS, color="0.85", zorder=0, label="factor 2")
    ax.set_yscale("log")
    ax.set_xlabel("t V0 / L")
    ax.set_ylabel(r"$\varepsilon = -\Delta E_k / \Delta t$")
    ax.set_title("3D Taylor-Green Re 1600, laminar start (CPU)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(f"{a.out}.{ext}", dpi=110)
    print(f"wrote {a.out}.png/.svg")


if __name__ == "__main__":
    main()
