"""`warp-sph render RUN_DIR` on small run directories (CPU, 160x90 pixels):

- a 3D run (a tank with a water box carrying a Gaussian vortex, so that Q > 0 in its core), single-phase and with
  the upper layer of the fluid made air (phase 1, synthetic two-phase): all four views are written, from the HDF5
  snapshots and from the USD stage of `warp-sph post --usd`;
- the pictures show what they should: the Q iso-surface changes the iso view (against Q = 1e9, no surface), the air
  view holds coloured spheres only where there is air, the Leonardo view is sepia with more ink where air reaches
  the surface;
- a 2D run gives the slice view; the 3D views give a clear error (exit 2), as do bad options.
"""
import json
import os

import numpy as np
import pytest
import warp as wp

wp.init()

import warp_sph as ws  # noqa: E402
from warp_sph import Kind  # noqa: E402
from warp_sph.cli import main  # noqa: E402
from warp_sph.io.hdf5 import read_snapshot, write_snapshot  # noqa: E402

mpimg = pytest.importorskip("matplotlib.image")

SMALL = ["--width", "160", "--height", "90", "--device", "cpu", "--quiet"]


def read_png(path):
    """The PNG read back with matplotlib as (H, W, 3) uint8."""
    return np.rint(mpimg.imread(path)[..., :3] * 255.0).astype(np.uint8)


def _vortex(c, omega=3.0, s2=0.02):
    def vel(X):
        r = X - c
        return omega * np.stack([-r[:, 2], np.zeros(len(X)), r[:, 0]], 1) * np.exp(-(r**2).sum(1) / s2)[:, None]
    return vel


@pytest.fixture(scope="module")
def run_dirs(tmp_path_factory):
    """{"single": 3D single-phase, "two": the same with phase 1 above z = 0.3, "flat": 2D} run folders."""
    base = tmp_path_factory.mktemp("render_runs")
    dx = 0.05
    sc = ws.Scene(dim=3, dx=dx, gravity=(0, 0, -9.81), model=ws.Model(c0=20.0, U_max=2.0, h_factor=1.5), name="vortex_box")
    sc.add_fluid_box((0, 0, 0), (0.6, 0.4, 0.4), velocity=_vortex(np.array([0.3, 0.2, 0.2])))
    sc.add_wall_box((0, 0, 0), (0.6, 0.4, 0.6))
    sc.set_domain((-0.3, -0.3, -0.3), (0.9, 0.7, 0.9))
    single = base / "single"
    single.mkdir()
    ws.Simulation(sc, device="cpu", quiet=True).save(str(single / "snapshot_00000.h5"))
    snap = read_snapshot(str(single / "snapshot_00000.h5"))
    assert snap["Q"].max() > 1.0
    snap["output_index"] = 0  # as the first snapshot of a run (Simulation.save outside a run numbers it -1)
    write_snapshot(str(single / "snapshot_00000.h5"), snap, json.dumps(snap["model"]))
    two = base / "two"
    two.mkdir()
    air = (snap["kind"] == Kind.FLUID) & (snap["x_full"][:, 2] > 0.3)
    snap["phase"] = np.where(air, 1, snap["phase"]).astype(np.int32)
    write_snapshot(str(two / "snapshot_00000.h5"), snap, json.dumps(snap["model"]))
    sc2 = ws.Scene(dim=2, dx=0.02, gravity=(0, -9.81), model=ws.Model(c0=20.0, U_max=2.0), name="flat")
    sc2.add_fluid_box((0, 0), (0.4, 0.2), velocity=lambda X: np.stack([X[:, 1], 0 * X[:, 0], 0 * X[:, 0]], 1))
    sc2.add_wall_box((0, 0), (0.6, 0.3))
    sc2.set_domain((-0.2, -0.2), (0.8, 0.6))
    flat = base / "flat"
    flat.mkdir()
    ws.Simulation(sc2, device="cpu", quiet=True).save(str(flat / "snapshot_00000.h5"))
    return {"single": str(single), "two": str(two), "flat": str(flat), "n_air": int(air.sum())}


def _views(out):
    return {v: os.path.join(out, v, f"{v}_00000.png") for v in ("iso", "air", "leonardo")} | {
        "slice_speed": os.path.join(out, "slice", "slice_speed_00000.png"),
        "slice_vorticity": os.path.join(out, "slice", "slice_vorticity_00000.png")}


def _saturated(img):
    f = img.astype(float) / 255
    return (f.max(axis=2) - f.min(axis=2)) > 0.15


def _ink(img):
    return (img.astype(float) / 255).mean(axis=2) < 0.5


def test_four_views_hdf5_and_pictures(run_dirs, tmp_path):
    out = str(tmp_path / "two")
    assert main(["render", run_dirs["two"], "--view", "all", "--q", "1", "--out", out] + SMALL) == 0
    files = _views(out)
    imgs = {k: read_png(p) for k, p in files.items()}  # all four views (two slice fields) were written
    for k, im in imgs.items():
        assert im.shape == (90, 160, 3), k
        assert len(np.unique(im.reshape(-1, 3), axis=0)) > 20, k  # a picture, not a flat fill
    # iso view: the Q = 1 surface is in the picture (differs from the one without it, Q = 1e9)
    none = str(tmp_path / "noq")
    assert main(["render", run_dirs["two"], "--view", "iso", "--q", "1e9", "--out", none] + SMALL) == 0
    diff = np.abs(imgs["iso"].astype(int) - read_png(_views(none)["iso"]).astype(int)).max(axis=2) > 10
    assert diff.sum() > 50
    # air view: coloured spheres (saturated viridis pixels) over white and grey glass
    assert _saturated(imgs["air"]).sum() > 0.03 * 160 * 90
    # leonardo: sepia paper (R > G > B) and more ink than the single-phase run (the air at the surface: circles)
    leo = imgs["leonardo"].astype(float)
    med = np.median(leo.reshape(-1, 3), axis=0)
    assert med[0] > med[1] > med[2]
    single = str(tmp_path / "single")
    assert main(["render", run_dirs["single"], "--view", "leonardo,slice", "--out", single] + SMALL) == 0
    leo1 = read_png(_views(single)["leonardo"])
    assert _ink(imgs["leonardo"]).sum() > _ink(leo1).sum() + 100
    # single-phase: --view all skips the air view, --view air is a clear error
    assert main(["render", run_dirs["single"], "--view", "all", "--out", single] + SMALL) == 0
    assert not os.path.exists(_views(single)["air"])
    assert main(["render", run_dirs["single"], "--view", "air", "--out", single] + SMALL) == 2


def test_four_views_from_usd_stage(run_dirs, tmp_path):
    import shutil

    from warp_sph.render.post_run import post_run

    d = str(tmp_path / "run")
    shutil.copytree(run_dirs["two"], d)
    post_run(d, q_iso=1.0, usd=True, device="cpu")
    assert main(["render", d, "--source", "usd"] + SMALL) == 0
    files = _views(os.path.join(d, "render"))
    for k, p in files.items():
        im = read_png(p)
        assert im.shape == (90, 160, 3), k
    assert _saturated(read_png(files["air"])).sum() > 0.03 * 160 * 90
    # the camera is the stage's: render/usd.py puts it at c + diag (0.9, -1.6, 0.9), looking at the centre c of the
    # particles' bounding box
    from warp_sph.render.views import RenderOptions, UsdSource

    fd = UsdSource(d, RenderOptions()).load(0)
    x = read_snapshot(os.path.join(d, "snapshot_00000.h5"))["x_full"].astype(float)
    c, diag = 0.5 * (x.min(0) + x.max(0)), np.linalg.norm(x.max(0) - x.min(0))
    np.testing.assert_allclose(fd.stage_camera.eye, c + diag * np.array([0.9, -1.6, 0.9]), rtol=1e-5)
    fwd = fd.stage_camera.basis()[0]
    np.testing.assert_allclose(fwd, (c - fd.stage_camera.eye) / np.linalg.norm(c - fd.stage_camera.eye), atol=1e-6)
    assert fd.q_iso == 1.0 and len(fd.air[0]) == run_dirs["n_air"] and fd.meshes["Q"].n_faces > 0


def test_parse_frames():
    from warp_sph.errors import ConfigError
    from warp_sph.render.views import parse_frames

    av = [0, 1, 2, 3, 5]
    assert parse_frames("all", av) == av and parse_frames("last", av) == [5] and parse_frames("first", av) == [0]
    assert parse_frames("1,3", av) == [1, 3] and parse_frames("1:4", av) == [1, 2, 3]
    assert parse_frames("::2", av) == [0, 2] and parse_frames("2:", av) == [2, 3, 5]
    for bad in ("4", "a", "1:2:0", "7:9"):
        with pytest.raises(ConfigError):
            parse_frames(bad, av)


def test_2d_run_slice_only_and_errors(run_dirs, tmp_path, capsys):
    out = str(tmp_path / "flat")
    assert main(["render", run_dirs["flat"], "--out", out] + SMALL) == 0
    assert sorted(os.listdir(out)) == ["slice"]
    assert len(os.listdir(os.path.join(out, "slice"))) == 2
    capsys.readouterr()
    assert main(["render", run_dirs["flat"], "--view", "iso", "--out", out] + SMALL) == 2
    assert "needs a 3D run" in capsys.readouterr().err
    for bad in (["--width", "0"], ["--frames", "x1"], ["--frames", "7"], ["--samples", "1.5"], ["--eye", "1,2"],
                ["--view", "top"], ["--range", "1,0"], ["--eye", "1,1,1", "--look-at", "1,1,1"]):
        assert main(["render", run_dirs["single"], "--out", out] + SMALL + bad) == 2, bad
        err = capsys.readouterr().err
        assert err.startswith("warp-sph: error:") and "Traceback" not in err, (bad, err)
    assert main(["render", str(tmp_path / "missing")] + SMALL) == 2


def test_render_without_matplotlib_is_one_line_error(run_dirs, tmp_path, capsys, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_mpl(name, *a, **k):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError("No module named 'matplotlib'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_mpl)
    out = str(tmp_path / "none")
    assert main(["render", run_dirs["flat"], "--out", out] + SMALL) == 2
    err = capsys.readouterr().err
    assert err == "warp-sph: error: warp-sph render needs matplotlib: pip install 'warp-sph[charts]'\n"
    assert not os.path.exists(out)  # refused before any frame is drawn
    assert main(["bench", "accuracy", "--tiny", "--out", out]) == 2
    assert capsys.readouterr().err == ("warp-sph: error: warp-sph bench accuracy needs matplotlib: "
                                       "pip install 'warp-sph[charts]'\n")
