"""`warp-sph bench accuracy --tiny`: the JSON, PNG and SVG exist and hold one series per variant and case
(read back: the PNG's size and each series' colour, the SVG's series groups and their points), the errors are
measured against the references and the Pareto front is the non-dominated set."""
import json
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import load_benchmark

from warp_sph.cli import main

_chart = load_benchmark("accuracy/chart.py")
PALETTE, pareto_front, series_id = _chart.PALETTE, _chart.pareto_front, _chart.series_id

SVG = "{http://www.w3.org/2000/svg}"

VARIANTS = ["default", "rk2", "classical", "pst-once", "support-3dx"]
CASES = {"taylor_green": 2, "hydrostatic": 2, "dam_break": 1, "rayleigh_taylor": 1}  # resolutions in the tiny ladders


def svg_points(path):
    """{group id: number of marked points (<use> elements)} of the series and front groups of a chart's SVG."""
    root = ET.parse(path).getroot()
    return {g.get("id"): len(g.findall(f".//{SVG}use")) for g in root.iter(f"{SVG}g")
            if g.get("id", "").startswith("series-") or g.get("id") == "pareto"}


def has_colour(img, rgb, n=20):
    """At least n pixels of img (H, W, >=3 floats) within 2/255 of the colour rgb."""
    return int(np.all(np.abs(img[..., :3] - np.asarray(rgb)) < 2.5 / 255, axis=2).sum()) >= n


def test_pareto_front_by_hand():
    pts = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (0.5, float("nan")), (5.0, 1.0)]
    assert pareto_front(pts) == [0, 1, 3]  # (3, 4) is dominated by (2, 3); (5, 1) by (4, 1); NaN never on it


def test_bench_accuracy_tiny(tmp_path, device):
    mpimg = pytest.importorskip("matplotlib.image")
    out = str(tmp_path / "res")
    assert main(["bench", "accuracy", "--tiny", "--device", device, "--out", out]) == 0
    js = [f for f in os.listdir(out) if f.endswith(".json")]
    assert js == [f"accuracy_tiny_{device.split(':')[0]}.json"]
    data = json.load(open(os.path.join(out, js[0])))
    assert data["mode"] == "tiny" and list(data["variants"]) == VARIANTS and "float64" in data["not_available"]
    bounds = {"taylor_green": 0.2, "hydrostatic": 0.1, "dam_break": 1.0, "rayleigh_taylor": 0.3}  # loose: tiny ladders, short runs
    for case, n_res in CASES.items():
        c = data["cases"][case]
        pts = c["points"]
        assert len(pts) == n_res * len(VARIANTS)
        for p in pts:
            assert p["blow_up"] is None, p
            assert 0.0 < p["error"] < bounds[case], p
            assert p["wall_seconds"] > 0 and p["steps"] > 0 and p["particle_steps_per_second"] > 0, p
        # the front: no point dominates a front point, every other point is dominated by one
        front = [p for p in pts if p["pareto"]]
        assert front and sorted([p["variant"], p["resolution"]] for p in front) == sorted(c["pareto"])
        for p in pts:
            dom = [q for q in pts if q["wall_seconds"] <= p["wall_seconds"] and q["error"] <= p["error"] and q is not p
                   and (q["wall_seconds"] < p["wall_seconds"] or q["error"] < p["error"])]
            assert bool(dom) != p["pareto"], (p, dom)
        png, svg = (os.path.join(out, f) for f in c["charts"][:2])
        img = mpimg.imread(png)
        assert img.shape[:2] == (620, 900)  # the chart's width x height
        groups = svg_points(svg)
        for k, v in enumerate(VARIANTS):  # each variant: its line and points in its colour, one marker per point
            assert groups[series_id(v)] == n_res, (case, v, groups)
            assert has_colour(img, PALETTE[k]), (case, v)
        assert groups["pareto"] == len(front)
        assert f"{case.replace('_', '-')}: error vs wall time" in open(svg).read()  # vector output: text as text
        assert not any(math.isnan(p["error"]) for p in pts)
    # the dam break's second chart: each run against the finest default run (here the one default run at 8)
    db = data["cases"]["dam_break"]
    assert db["self_convergence"]["reference"] == ["default", 8] and len(db["charts"]) == 4
    for p in db["points"]:
        e = p["self_convergence_error"]
        assert (e is None) if p["variant"] == "default" else (0.0 < e < 1.0), p
    assert os.path.exists(os.path.join(out, "accuracy_tiny_dam_break_self.svg"))
    # Taylor-Green's second error (L1 against the exact field) has a chart of its own
    tg = data["cases"]["taylor_green"]
    assert tg["charts"][2:] == ["accuracy_tiny_taylor_green_l1.png", "accuracy_tiny_taylor_green_l1.svg"]
    assert all(0.0 < p["l1_velocity_error"] < 0.2 for p in tg["points"])
    assert sum(n for g, n in svg_points(os.path.join(out, tg["charts"][3])).items() if g != "pareto") == len(tg["points"])
    # --replot redraws every chart from the JSON alone and keeps the file's chart lists
    for f in os.listdir(out):
        if f.endswith((".png", ".svg")):
            os.remove(os.path.join(out, f))
    _accuracy_module().replot(os.path.join(out, js[0]))
    again = json.load(open(os.path.join(out, js[0])))
    for case, c in data["cases"].items():
        assert again["cases"][case]["charts"] == c["charts"]
        assert all(os.path.exists(os.path.join(out, f)) for f in c["charts"])


def _accuracy_module():
    import importlib.util
    path = os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks", "accuracy", "accuracy.py")
    spec = importlib.util.spec_from_file_location("acc_for_test", path)
    acc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(acc)
    return acc


def test_self_convergence_errors_by_hand():
    acc = _accuracy_module()
    pts = [{"variant": "default", "resolution": 10, "Z": [1.0, 2.0]}, {"variant": "default", "resolution": 20, "Z": [1.0, 1.0]},
           {"variant": "rk2", "resolution": 40, "Z": [4.0, 5.0]}, {"variant": "rk2", "resolution": 20, "Z": None}]
    errs, ref = acc.self_convergence_errors(pts, "Z")
    assert ref == ("default", 20)  # the finest default run, not the finer rk2 one
    assert errs[1] is None and errs[3] is None
    assert math.isclose(errs[0], math.sqrt(0.5)) and math.isclose(errs[2], math.sqrt(12.5))  # RMS of (3, 4)
    errs, ref = acc.self_convergence_errors([p for p in pts if p["variant"] == "rk2"], "Z")
    assert ref == ("rk2", 40) and errs == [None, None]


def test_bench_accuracy_bad_names(tmp_path, capsys):
    assert main(["bench", "accuracy", "--tiny", "--variant", "rk3", "--out", str(tmp_path)]) == 2
    assert "unknown variant 'rk3'" in capsys.readouterr().err
    assert main(["bench", "accuracy", "--tiny", "--case", "poiseuille", "--out", str(tmp_path)]) == 2
    assert "unknown accuracy case 'poiseuille'" in capsys.readouterr().err
    assert main(["bench", "accuracy", "--tiny", "--warm-jobs", "-1", "--out", str(tmp_path)]) == 2
    assert "--warm-jobs must be >= 0" in capsys.readouterr().err
    # a bad name is refused before any warm-up process starts
    assert main(["bench", "accuracy", "--tiny", "--warm-jobs", "2", "--variant", "rk3", "--out", str(tmp_path)]) == 2
    assert "unknown variant 'rk3'" in capsys.readouterr().err


def test_bench_accuracy_warm_jobs_compile_then_run(tmp_path, capsys):
    pytest.importorskip("matplotlib")  # the charts at the end
    out = str(tmp_path / "res")
    assert main(["bench", "accuracy", "--tiny", "--device", "cpu", "--case", "taylor_green", "--variant", "rk2",
                 "--warm-jobs", "2", "--out", out]) == 0
    text = capsys.readouterr().out
    assert "kernels compiled in" in text and "warm-up failed" not in text
    data = json.load(open(os.path.join(out, "accuracy_tiny_cpu.json")))
    assert [p["variant"] for p in data["cases"]["taylor_green"]["points"]] == ["rk2", "rk2"]


def test_bench_accuracy_options_are_the_benchmarks_own(tmp_path, capsys):
    # the CLI hands the options to benchmarks/accuracy/accuracy.py's parser: its help, and its refusal of an unknown option
    assert main(["bench", "accuracy", "--help"]) == 0
    help_text = capsys.readouterr().out
    for opt in ("--quick", "--tiny", "--case", "--variant", "--warm-jobs", "rayleigh_taylor"):
        assert opt in help_text, opt
    assert main(["bench", "accuracy", "--tiny", "--bogus", "--out", str(tmp_path)]) == 2
    assert "unrecognized arguments: --bogus" in capsys.readouterr().err
    assert main(["bench", "accuracy", "--quick", "--tiny"]) == 2  # mutually exclusive
    assert "not allowed with" in capsys.readouterr().err
