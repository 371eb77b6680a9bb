"""Blender opens the USD stage: an optional `slow` test, run when a venv with bpy==5.0.1
exists (WARP_SPH_BPY_PYTHON, default /work/venv-bpy/bin/python; bpy pins numpy < 2, hence its own venv).

bpy.ops.wm.usd_import must give an animated point cloud for /World/Water whose point count and `velocity`
attribute match the HDF5 snapshot at every frame, and meshes for the free surface and the walls."""
import json
import os
import subprocess

import numpy as np
import pytest

from warp_sph import Kind
from warp_sph.cli import main
from warp_sph.io.hdf5 import read_snapshot

BPY_PYTHON = os.environ.get("WARP_SPH_BPY_PYTHON", "/work/venv-bpy/bin/python")

SCRIPT = r"""
import json, sys
import bpy
path, out = sys.argv[-2], sys.argv[-1]
bpy.ops.wm.read_factory_settings(use_empty=True)
res = bpy.ops.wm.usd_import(filepath=path)
sc = bpy.context.scene
rep = {"result": list(res), "frame_start": sc.frame_start, "frame_end": sc.frame_end, "types": {}, "frames": {}}
for ob in bpy.data.objects:
    rep["types"][ob.name] = ob.type
for f in range(sc.frame_start, sc.frame_end + 1):
    sc.frame_set(f)
    dg = bpy.context.evaluated_depsgraph_get()
    fr = {}
    for name in ("Water", "FreeSurface", "Walls"):
        e = bpy.data.objects[name].evaluated_get(dg)
        if e.type == "POINTCLOUD":
            pc = e.data
            vel = pc.attributes.get("velocity")
            v = [list(vel.data[i].vector) for i in range(len(vel.data))] if vel is not None else None
            fr[name] = {"n": len(pc.points), "co": [list(p.co) for p in pc.points], "velocity": v}
        else:
            fr[name] = {"verts": len(e.data.vertices), "polys": len(e.data.polygons)}
    rep["frames"][f] = fr
json.dump(rep, open(out, "w"))
"""


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isfile(BPY_PYTHON), reason=f"no bpy venv at {BPY_PYTHON}")
def test_blender_imports_animated_point_cloud(tmp_path):
    out = str(tmp_path / "run")
    assert main(["run", "dam_break_3d", "--resolution", "6", "--t-end", "0.06", "--output-every", "0.02",
                 "--device", "cpu", "--out", out, "--usd", "--quiet"]) == 0
    script = tmp_path / "probe.py"
    script.write_text(SCRIPT)
    rep_path = tmp_path / "report.json"
    subprocess.run([BPY_PYTHON, str(script), os.path.join(out, "usd", "run.usdc"), str(rep_path)], check=True,
                   timeout=600, capture_output=True)
    rep = json.loads(rep_path.read_text())
    assert rep["result"] == ["FINISHED"]
    assert rep["types"]["Water"] == "POINTCLOUD"
    assert rep["types"]["FreeSurface"] == "MESH" and rep["types"]["Walls"] == "MESH"
    assert (rep["frame_start"], rep["frame_end"]) == (0, 3)
    for k in range(4):
        snap = read_snapshot(os.path.join(out, f"snapshot_{k:05d}.h5"))
        sel = (snap["kind"] == Kind.FLUID) & (snap["phase"] == 0)
        fr = rep["frames"][str(k)]
        assert fr["Water"]["n"] == int(sel.sum())
        np.testing.assert_allclose(np.array(fr["Water"]["co"]), snap["x_full"][sel], atol=1e-6)
        assert fr["Water"]["velocity"] is not None
        np.testing.assert_allclose(np.array(fr["Water"]["velocity"]), snap["v"][sel], atol=1e-6)
        assert fr["FreeSurface"]["polys"] > 100 and fr["Walls"]["polys"] > 100
