"""USD stage and XDMF sidecar of a short 3D dam break, on the CPU.

The run: dam_break_3d at resolution 6 (144 fluid + 2136 wall particles), 4 output frames, written with
`warp-sph run ... --usd`.  Checks compare the USD data with the HDF5 snapshots of the same run (bit-for-bit
positions), the counts with the particle counts, and the structure with the USD schema and pxr.UsdValidation."""
import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom, UsdValidation

from warp_sph import Kind
from warp_sph.cli import main
from warp_sph.io.hdf5 import read_snapshot

EVERY = 0.02


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("usd_run"))
    rc = main(["run", "dam_break_3d", "--resolution", "6", "--t-end", "0.06", "--output-every", str(EVERY),
               "--device", "cpu", "--out", out, "--usd", "--q", "-0.5", "--quiet"])
    assert rc == 0
    return out


def snapshots(run_dir):
    return sorted(f for f in os.listdir(run_dir) if f.startswith("snapshot_") and f.endswith(".h5"))


def validation_errors(stage):
    reg = UsdValidation.ValidationRegistry()
    ctx = UsdValidation.ValidationContext(reg.GetOrLoadAllValidators())
    return [e for e in ctx.Validate(stage) if e.GetType() == UsdValidation.ValidationErrorType.Error]


def test_usd_stage_structure_counts_and_positions(run_dir):
    top = os.path.join(run_dir, "usd", "run.usdc")
    stage = Usd.Stage.Open(top)
    assert stage is not None
    assert UsdGeom.GetStageUpAxis(stage) == "Z" and UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert stage.GetTimeCodesPerSecond() == pytest.approx(1.0 / EVERY)
    files = snapshots(run_dir)
    assert len(files) == 4
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0.0, 3.0)
    types = {"/World/Water": "Points", "/World/Air": "Points", "/World/Iso/Q": "Mesh", "/World/FreeSurface": "Mesh",
             "/World/Walls": "Mesh", "/World/Trajectories": "BasisCurves", "/World/Camera": "Camera"}
    for path, t in types.items():
        prim = stage.GetPrimAtPath(path)
        assert prim.IsValid() and prim.GetTypeName() == t, path
    water, air = UsdGeom.Points(stage.GetPrimAtPath("/World/Water")), UsdGeom.Points(stage.GetPrimAtPath("/World/Air"))
    assert not water.GetPrim().HasAttribute("primvars:velocity")  # velocities only (Blender)
    curves = UsdGeom.BasisCurves(stage.GetPrimAtPath("/World/Trajectories"))
    n_faces_Q = 0
    for k, f in enumerate(files):
        snap = read_snapshot(os.path.join(run_dir, f))
        assert int(snap["output_index"]) == k
        fluid = snap["kind"] == Kind.FLUID
        for pts, sel in ((water, fluid & (snap["phase"] == 0)), (air, fluid & (snap["phase"] != 0))):
            n = int(sel.sum())
            x = np.array(pts.GetPointsAttr().Get(k), dtype=np.float32)
            assert x.shape == (n, 3) or (n == 0 and x.size == 0)
            assert len(pts.GetVelocitiesAttr().Get(k)) == n and len(pts.GetWidthsAttr().Get(k)) == n
            api = UsdGeom.PrimvarsAPI(pts)
            for name in ("speed", "Q", "vorticity", "phase"):
                assert len(api.GetPrimvar(name).Get(k)) == n, name
            if n:
                assert np.array_equal(x, snap["x_full"][sel])  # bit-for-bit
                v = np.array(pts.GetVelocitiesAttr().Get(k))
                assert np.array_equal(v, snap["v"][sel])
                assert np.array_equal(np.array(api.GetPrimvar("Q").Get(k)), snap["Q"][sel])
        for path in ("/World/Iso/Q", "/World/FreeSurface"):
            m = UsdGeom.Mesh(stage.GetPrimAtPath(path))
            p = m.GetPointsAttr().Get(k)
            counts, idx = np.array(m.GetFaceVertexCountsAttr().Get(k)), np.array(m.GetFaceVertexIndicesAttr().Get(k))
            assert counts.sum() == len(idx) and (len(idx) == 0 or idx.max() < len(p))
            assert len(UsdGeom.PrimvarsAPI(m).GetPrimvar("speed").Get(k)) == len(p)
            if path == "/World/FreeSurface":
                assert len(counts) > 100  # the water column has a surface
            else:
                n_faces_Q += len(counts)
        vc = np.array(curves.GetCurveVertexCountsAttr().Get(k))
        assert len(vc) == min(64, int(fluid.sum())) and np.all(vc == max(k + 1, 2))
        ids = np.array(UsdGeom.PrimvarsAPI(curves).GetPrimvar("particle_id").Get(k))
        tp = np.array(curves.GetPointsAttr().Get(k)).reshape(len(vc), -1, 3)
        assert np.array_equal(tp[:, -1], snap["x_full"][np.searchsorted(snap["id"], ids)])
    assert n_faces_Q > 0  # Q < -0.5 s^-2 (strain-dominated) regions exist in the collapsing column
    walls = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Walls"))
    assert len(walls.GetFaceVertexCountsAttr().Get()) > 100
    assert validation_errors(stage) == []


def test_usd_validation_can_fail(tmp_path):
    """The validator used above reports errors (a stage without metersPerUnit / upAxis / defaultPrim)."""
    layer = Sdf.Layer.CreateNew(str(tmp_path / "bad.usda"))
    stage = Usd.Stage.Open(layer)
    UsdGeom.Points.Define(stage, "/P")
    assert len(validation_errors(stage)) > 0


def test_post_usd_from_hdf5_matches(run_dir):
    """`warp-sph post --usd --every 2 --usda` writes the same positions from the HDF5 files (frames 0, 2)."""
    work = os.path.join(run_dir, "post_copy")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    for f in snapshots(run_dir):
        shutil.copy(os.path.join(run_dir, f), work)
    assert main(["post", work, "--usd", "--every", "2", "--usd-format", "usda", "--device", "cpu", "--quiet",
                 "--recompute"]) == 0
    stage = Usd.Stage.Open(os.path.join(work, "usd", "run.usda"))
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0.0, 2.0)
    assert stage.GetTimeCodesPerSecond() == pytest.approx(1.0 / EVERY, rel=1e-6)
    water = UsdGeom.Points(stage.GetPrimAtPath("/World/Water"))
    for k in (0, 2):
        snap = read_snapshot(os.path.join(work, f"snapshot_{k:05d}.h5"))
        sel = (snap["kind"] == Kind.FLUID) & (snap["phase"] == 0)
        assert np.array_equal(np.array(water.GetPointsAttr().Get(k), np.float32), snap["x_full"][sel])
        # Q recomputed from the HDF5 state equals the Q the run stored (same kernel, same state)
        q = np.array(UsdGeom.PrimvarsAPI(water).GetPrimvar("Q").Get(k))
        np.testing.assert_allclose(q, snap["Q"][sel], rtol=1e-4, atol=1e-3 * max(1.0, np.abs(snap["Q"]).max()))
    assert validation_errors(stage) == []


def _dtype_of(item):
    nt, prec = item.get("NumberType", "Float"), int(item.get("Precision", "4"))
    return np.dtype({"Float": "f", "Int": "i", "UInt": "u"}[nt] + str(prec))


def check_xdmf(run_dir, dim):
    tree = ET.parse(os.path.join(run_dir, "snapshots.xdmf"))
    root = tree.getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0"
    coll = root.find("Domain/Grid")
    assert coll.get("GridType") == "Collection" and coll.get("CollectionType") == "Temporal"
    grids = coll.findall("Grid")
    assert len(grids) == len(snapshots(run_dir))
    times = [float(g.find("Time").get("Value")) for g in grids]
    assert times == sorted(times) and len(set(times)) == len(times)
    for g in grids:
        topo, geo = g.find("Topology"), g.find("Geometry")
        assert topo.get("TopologyType") == "Polyvertex" and topo.find("DataItem") is not None
        assert geo.get("GeometryType") == "XYZ"
        n = int(topo.get("NumberOfElements"))
        assert geo.find("DataItem").get("Dimensions") == f"{n} 3"
        names = {a.get("Name"): a for a in g.findall("Attribute")}
        assert {"v", "rho", "p", "Q", "vorticity", "free_surface", "id"} <= set(names)
        assert names["v"].get("AttributeType") == ("Vector" if dim == 3 else "Matrix")
        for item in g.iter("DataItem"):
            assert item.get("Format") == "HDF"
            fname, _, dset = item.text.strip().partition(":")
            with h5py.File(os.path.join(run_dir, fname), "r") as f:
                assert dset in f, item.text
                shape = tuple(int(s) for s in item.get("Dimensions").split())
                assert f[dset].shape == shape, (item.text, f[dset].shape, shape)
                assert f[dset].dtype == _dtype_of(item), item.text
        conn = topo.find("DataItem").text.strip().split(":")
        with h5py.File(os.path.join(run_dir, conn[0]), "r") as f:
            assert np.array_equal(f[conn[1].lstrip("/")][()], np.arange(n))


def test_xdmf_sidecar_3d(run_dir):
    check_xdmf(run_dir, 3)


def test_xdmf_sidecar_and_usd_2d(tmp_path):
    """2D run: XDMF geometry from the (N, 3) x_full, 2-component v as a Matrix; USD points (y up), no meshes."""
    import warp_sph as ws
    from warp_sph import scenes
    from warp_sph.render.usd import UsdRunWriter

    scene = scenes.load("dam_break_2d", resolution=8)
    sim = ws.Simulation(scene, device="cpu", out_dir=str(tmp_path), quiet=True)
    w = UsdRunWriter(str(tmp_path / "usd"), 0.01, fmt="usda")
    sim.run(0.02, output_every=0.01, callback=lambda s: w.write_frame(s.last_snapshot))
    check_xdmf(str(tmp_path), 2)
    with h5py.File(tmp_path / "snapshot_00000.h5", "r") as f:
        assert f["x"].shape[1] == 2 and f["x_full"].shape[1] == 3
    stage = Usd.Stage.Open(str(tmp_path / "usd" / "run.usda"))
    assert UsdGeom.GetStageUpAxis(stage) == "Y"
    snap = read_snapshot(str(tmp_path / "snapshot_00002.h5"))
    sel = snap["kind"] == Kind.FLUID
    assert np.array_equal(np.array(UsdGeom.Points(stage.GetPrimAtPath("/World/Water")).GetPointsAttr().Get(2),
                                   np.float32), snap["x_full"][sel])
    assert len(UsdGeom.Points(stage.GetPrimAtPath("/World/Walls")).GetPointsAttr().Get()) == snap["n_wall"]
    assert validation_errors(stage) == []


def test_post_bad_input_is_config_error(tmp_path, capsys):
    assert main(["post", str(tmp_path / "missing"), "--device", "cpu"]) == 2
    assert "RUN_DIR" in capsys.readouterr().err
    assert main(["post", str(tmp_path), "--every", "0", "--device", "cpu"]) == 2
    assert "--every" in capsys.readouterr().err
    assert main(["post", str(tmp_path), "--q", "nan", "--device", "cpu"]) == 2
    assert "--q" in capsys.readouterr().err


def test_killed_run_leaves_openable_stage(tmp_path):
    out = str(tmp_path / "killed")
    cmd = [sys.executable, "-m", "warp_sph.cli", "run", "dam_break_3d", "--resolution", "6", "--t-end", "50",
           "--output-every", "0.005", "--device", "cpu", "--out", out, "--usd", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    fdir = os.path.join(out, "usd", "frames")
    try:
        t0 = time.time()
        while time.time() - t0 < 120:
            if os.path.isdir(fdir) and len([f for f in os.listdir(fdir) if f.startswith("frame_")]) >= 4:
                break
            assert proc.poll() is None, "the run ended before it was killed"
            time.sleep(0.05)
        else:
            pytest.fail("no USD frames within 120 s")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    on_disk = sorted(int(f[6:11]) for f in os.listdir(fdir) if f.startswith("frame_") and f.endswith(".usdc"))
    stage = Usd.Stage.Open(os.path.join(out, "usd", "run.usdc"))
    listed = [int(a[1]) for a in Usd.ClipsAPI(stage.GetPrimAtPath("/World")).GetClipActive()]
    assert set(listed) <= set(on_disk) and len(on_disk) - len(listed) <= 1  # at most the frame being written
    assert len(listed) >= 3 and listed == list(range(len(listed)))
    assert stage.GetEndTimeCode() == listed[-1]
    water = UsdGeom.Points(stage.GetPrimAtPath("/World/Water"))
    for k in listed:
        snap = read_snapshot(os.path.join(out, f"snapshot_{k:05d}.h5"))
        sel = (snap["kind"] == Kind.FLUID) & (snap["phase"] == 0)
        assert np.array_equal(np.array(water.GetPointsAttr().Get(k), np.float32), snap["x_full"][sel])


def test_post_fills_diagnostics_of_old_snapshots(run_dir):
    """`warp-sph post RUN_DIR` (no --usd) adds Q / vorticity / velocity_gradient to snapshots that lack them."""
    work = os.path.join(run_dir, "old_format")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    ref = {}
    for f in snapshots(run_dir)[:2]:
        shutil.copy(os.path.join(run_dir, f), work)
        with h5py.File(os.path.join(work, f), "a") as h:
            ref[f] = {k: h[k][()] for k in ("Q", "vorticity", "velocity_gradient")}
            for k in ref[f]:
                del h[k]
    assert main(["post", work, "--device", "cpu", "--quiet"]) == 0
    for f, fields in ref.items():
        snap = read_snapshot(os.path.join(work, f))
        for k, v in fields.items():
            np.testing.assert_allclose(snap[k], v, rtol=1e-4, atol=1e-4 * max(1.0, np.abs(v).max()), err_msg=k)
    assert os.path.isfile(os.path.join(work, "snapshots.xdmf"))


def test_post_says_when_the_q_level_meets_no_flow(run_dir, capsys):
    """`post --usd` with a Q level above every particle's Q (the default 200 1/s^2 is the davinci_jet's) says so and
    names the largest Q of the fluid over the frames; a level that the flow crosses draws faces and says nothing."""
    from warp_sph.render.post_run import post_run

    work = os.path.join(run_dir, "post_q")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    for f in snapshots(run_dir):
        shutil.copy(os.path.join(run_dir, f), work)
    fluid_q = [s["Q"][s["kind"] == Kind.FLUID] for s in (read_snapshot(os.path.join(work, f)) for f in snapshots(work))]
    q_max, q_min = max(float(q.max()) for q in fluid_q), min(float(q.min()) for q in fluid_q)
    assert q_max < 200.0 and q_min < q_max
    capsys.readouterr()
    assert main(["post", work, "--usd", "--device", "cpu"]) == 0
    out = capsys.readouterr().out
    assert "no Q = 200 1/s^2 surface in any frame" in out and f"at most {q_max:.3g} 1/s^2" in out
    assert post_run(work, q_iso=200.0, usd=True, device="cpu")["q_max"] == pytest.approx(q_max, rel=1e-6)
    level = 0.5 * (q_min + q_max)  # crossed by the particles' Q in at least one frame
    assert main(["post", work, "--usd", "--q", repr(level), "--device", "cpu"]) == 0
    assert "no Q =" not in capsys.readouterr().out
