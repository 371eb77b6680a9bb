"""The parser of every command's options (argparse; its errors are returned as exit code 2, see common.py)."""
from __future__ import annotations

import argparse

from .common import PROG, ArgumentParser


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog=PROG, description="delta-LES-SPH fluid solver in NVIDIA Warp")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    sub.required = True
    sub.add_parser("list", help="list the scenes with their default resolution and end time")
    r = sub.add_parser("run", help="run a scene (HDF5 snapshots and summary.json in --out)")
    r.add_argument("scene", metavar="SCENE", help="scene name (see `warp-sph list`)")
    r.add_argument("--device", help="cpu, cuda or cuda:N (default: cuda if available, else cpu)")
    r.add_argument("--resolution", metavar="N", help="scene resolution (scene-specific, see `warp-sph list`)")
    r.add_argument("--t-end", metavar="T", help="end time [s] (default: the scene's)")
    r.add_argument("--out", metavar="DIR", help="output folder (default: runs/SCENE)")
    r.add_argument("--output-every", metavar="T", help="snapshot interval [s] (default: the scene's)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a warp_sph.Model field or a scene parameter (repeatable)")
    r.add_argument("--perf", action="append", default=[], metavar="KEY=VALUE",
                   help="a speed setting, a warp_sph.Performance field (repeatable; e.g. neighbour_list=false); "
                        "results do not depend on it beyond round-off")
    r.add_argument("--restart", metavar="SNAP.h5", help="continue from a snapshot (its time and step)")
    r.add_argument("--resume", action="store_true",
                   help="continue the run in --out from its latest snapshot or checkpoint (same scene, resolution, "
                        "--set and model; summary.json covers all pieces); a finished run is left as it is")
    r.add_argument("--overwrite", action="store_true",
                   help="replace the run that --out holds (its snapshots, summary, checkpoint, XDMF, usd/, render/)")
    r.add_argument("--wall-limit", metavar="SECONDS",
                   help="stop cleanly at this wall-clock time from the start of the command: checkpoint.h5 and the "
                        "summary are written, exit 0; --resume continues")
    r.add_argument("--quiet", action="store_true", help="print errors only")
    r.add_argument("--capacity", metavar="N", help="particle slots on the device (open boundaries; default: the "
                   "scene's, else 1.5 x the initial count + 1024)")
    r.add_argument("--usd", action="store_true", help="write a USD stage during the run (OUT/usd/run.usdc)")
    r.add_argument("--usd-format", choices=("usdc", "usda"), default="usdc", help="USD file format (default usdc)")
    r.add_argument("--q", default="200", metavar="Q", help="Q iso-surface value [1/s^2] (default 200)")
    v = sub.add_parser("validate", help="run validation cases against analytic or published results")
    v.add_argument("cases", nargs="*", metavar="CASE", help="cases to run (default: all)")
    v.add_argument("--device", help="cpu, cuda or cuda:N (default: cuda if available, else cpu)")
    v.add_argument("--quick", action="store_true", help="smaller, shorter versions of the cases")
    b = sub.add_parser("bench", help="benchmarks: `bench accuracy` = error vs wall time over resolutions and variants")
    b.add_argument("benchmark", choices=("accuracy",), help="accuracy: JSON + PNG/SVG charts in --out")
    b.add_argument("options", nargs=argparse.REMAINDER, metavar="...",
                   help="the benchmark's own options (`warp-sph bench accuracy --help`: --device, --quick, --tiny, "
                        "--out, --case, --variant, --warm-jobs)")
    q = sub.add_parser("post", help="post-process a run's snapshots: Q/vorticity, XDMF sidecar, USD (--usd)")
    q.add_argument("run_dir", metavar="RUN_DIR", help="the run's output folder (snapshot_*.h5)")
    q.add_argument("--q", default="200", metavar="Q", help="Q iso-surface value [1/s^2] (default 200)")
    q.add_argument("--usd", action="store_true", help="write the USD stage (RUN_DIR/usd/run.usdc)")
    q.add_argument("--usd-format", choices=("usdc", "usda"), default="usdc", help="USD file format (default usdc)")
    q.add_argument("--every", default="1", metavar="N", help="every N-th snapshot (default 1)")
    q.add_argument("--device", help="cpu, cuda or cuda:N (default: cuda if available, else cpu)")
    q.add_argument("--recompute", action="store_true", help="recompute Q/vorticity even where stored")
    q.add_argument("--ftle", metavar="T", help="add the FTLE over the window T [s] (dataset ftle; T < 0: backward, "
                                               "dataset ftle_backward) to each snapshot that has one at t + T")
    q.add_argument("--ftle-iso", metavar="S", help="with --ftle, 3D: write usd/ftle_K.usdc, the FTLE = S [1/s] "
                                                   "iso-surface of each such snapshot")
    q.add_argument("--quiet", action="store_true", help="print errors only")
    g = sub.add_parser("render", help="render a run's frames to PNG: iso-surfaces, slices, air, Leonardo top view")
    g.add_argument("run_dir", metavar="RUN_DIR", help="the run's output folder (snapshot_*.h5 and/or usd/run.usdc)")
    g.add_argument("--view", action="append", metavar="VIEW",
                   help="iso, slice, air, leonardo or all (repeatable or comma-separated; default all)")
    g.add_argument("--style", choices=("shaded", "leonardo"), default="shaded",
                   help="drawing style of the iso and air views (default shaded)")
    g.add_argument("--frames", default="all", metavar="SEL",
                   help="all, first, last, K, K1,K2,... or A:B[:S] (snapshot indices; default all)")
    g.add_argument("--device", help="cpu, cuda or cuda:N (default: cuda if available, else cpu)")
    g.add_argument("--width", default="1920", metavar="PX", help="image width (default 1920)")
    g.add_argument("--height", default="1080", metavar="PX", help="image height (default 1080)")
    g.add_argument("--samples", default="1", metavar="N", help="rays per pixel (antialiasing; default 1)")
    g.add_argument("--cmap", choices=("viridis", "coolwarm", "jet", "grey", "sepia"),
                   help="colour map (default: viridis for |u|, coolwarm for vorticity)")
    g.add_argument("--range", metavar="LO,HI", help="colour range (default: from the frame's data)")
    g.add_argument("--q", default="200", metavar="Q", help="Q iso-surface value [1/s^2] (default 200; HDF5 source)")
    g.add_argument("--source", choices=("auto", "usd", "hdf5"), default="auto",
                   help="geometry from the USD stage or the snapshots (default: usd if RUN_DIR/usd exists)")
    g.add_argument("--eye", metavar="X,Y,Z", help="camera position [m] (with --look-at)")
    g.add_argument("--look-at", metavar="X,Y,Z", help="camera target [m]")
    g.add_argument("--up", metavar="X,Y,Z", help="camera up vector (default 0,0,1)")
    g.add_argument("--fov", metavar="DEG", help="vertical field of view [deg] (default: fitted to the scene)")
    g.add_argument("--shadows", action="store_true", help="cast shadows (one more ray per hit)")
    g.add_argument("--out", metavar="DIR", help="output folder (default RUN_DIR/render)")
    g.add_argument("--quiet", action="store_true", help="print errors only")
    return p
