"""benchmarks/speed/bench_post.py (its GPU run is at >= 5M particles) works at a tiny size on the CPU:
every stage is timed, the frame is written and the USD stage holds it."""
import importlib.util
import os

from pxr import Usd, UsdGeom

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_bench_post_tiny_cpu(tmp_path):
    spec = importlib.util.spec_from_file_location("bench_post", os.path.join(ROOT, "benchmarks", "speed", "bench_post.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    r = mod.main(["--device", "cpu", "--resolution", "8", "--steps", "2", "--out", str(tmp_path)])
    assert r["fluid_particles"] == 5 * 8 * 8  # the 0.4 x 0.6 x 0.6 m column at dx = 0.6 / 8 (floor(0.4 / dx) = 5)
    assert r["steps_s"] > 0 and r["post"]["total_s"] > 0
    for k in ("snapshot_with_diagnostics_s", "diagnostics_kernel_s", "grid_and_marching_cubes_s", "usd_frame_write_s"):
        assert r["post"][k] > 0, k
    assert r["post"]["faces_free_surface"] > 100
    stage = Usd.Stage.Open(os.path.join(str(tmp_path), "usd", "run.usdc"))
    pts = UsdGeom.Points(stage.GetPrimAtPath("/World/Water")).GetPointsAttr().Get(0)
    assert len(pts) == r["fluid_particles"]
    assert r["usd_bytes_per_particle_frame"] > 28  # at least points + velocities (24 B) + widths (4 B)
