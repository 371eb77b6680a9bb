"""The Da Vinci jet and its renders on the CPU: a two-phase `davinci_jet` run dir (H_J/dx = 5, a small pool, 0.06 s) from the CLI, then
`warp-sph render` produces the four views (3D iso-surface, slice, air particles, leonardo top view)."""
import glob
import json
import os

import numpy as np
import pytest

from warp_sph import Kind
from warp_sph.cli import main
from warp_sph.io.hdf5 import read_snapshot

mpimg = pytest.importorskip("matplotlib.image")


def read_png(path):
    """The PNG read back with matplotlib as (H, W, 3) uint8."""
    return np.rint(mpimg.imread(path)[..., :3] * 255.0).astype(np.uint8)


def test_davinci_two_phase_run_and_four_views(tmp_path):
    out = str(tmp_path / "dv")
    rc = main(["run", "davinci_jet", "--resolution", "5", "--set", "phases=2", "--set", "pool_length=3",
               "--set", "pool_width=2.5", "--t-end", "0.06", "--output-every", "0.03", "--device", "cpu",
               "--out", out, "--quiet"])
    assert rc == 0
    summary = json.load(open(os.path.join(out, "summary.json")))
    m = summary["metrics"][-1]
    assert m["mass_in_total"] > 0 and "air_volume_fraction_below_surface" in m
    snaps = sorted(glob.glob(os.path.join(out, "snapshot_*.h5")))
    last = read_snapshot(snaps[-1])
    air = (last["kind"] == Kind.FLUID) & (last["phase"] == 1)
    assert air.sum() > 0  # air of the jet's frame and random sites has entered through the inlet
    assert len(np.unique(last["id"])) == len(last["id"])
    rc = main(["render", out, "--view", "all", "--frames", "last", "--width", "160", "--height", "90",
               "--device", "cpu", "--quiet"])
    assert rc == 0
    for view in ("iso", "slice", "air", "leonardo"):
        files = glob.glob(os.path.join(out, "render", view, "*.png"))
        assert files, view
        img = read_png(files[0])
        assert img.shape[:2] == (90, 160) and img.std() > 0, view  # a picture, not a blank frame
