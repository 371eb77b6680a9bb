"""benchmarks/speed/bench_render.py (its GPU run: a 1080p frame of >= 1M triangles + >= 1M
particles in < 2 s) works at a tiny size on the CPU: the iso-surface is extracted, the frame is timed and written."""
import importlib.util
import os

import numpy as np
import pytest

mpimg = pytest.importorskip("matplotlib.image")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def read_png(path):
    """The PNG read back with matplotlib as (H, W, 3) uint8."""
    return np.rint(mpimg.imread(path)[..., :3] * 255.0).astype(np.uint8)


def test_bench_render_tiny_cpu(tmp_path):
    spec = importlib.util.spec_from_file_location("bench_render", os.path.join(ROOT, "benchmarks", "speed", "bench_render.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    png = str(tmp_path / "f.png")
    r = mod.main(["--device", "cpu", "--side", "12", "--period", "6", "--particles", "300", "--width", "96",
                  "--height", "54", "--repeat", "1", "--png", png])
    assert r["lattice_particles"] == 12**3 and r["particles"] == 300
    # the gyroid level set has area ~ 3.1 L^3 / period per unit volume: a few hundred triangles at least here
    assert r["triangles"] > 300
    assert r["frame_render_s"] > 0 and r["iso_extract_s"] > 0 and r["bvh_build_s"] >= 0
    assert 0.05 < r["pixels_hit_fraction"] < 0.95
    img = read_png(png)
    assert img.shape == (54, 96, 3) and len(np.unique(img.reshape(-1, 3), axis=0)) > 20
