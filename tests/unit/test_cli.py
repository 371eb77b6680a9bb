"""warp-sph command line: list, run (summary.json, snapshots), error reporting, blow-up, validate.

All runs are tiny (dam_break_2d at resolution 16, a few ms of simulated time) so that they take well under a second on
the Warp CPU backend once the kernels are compiled."""
import json
import os
import subprocess
import sys
import types

import h5py
import numpy as np
import pytest

import warp_sph as ws
from warp_sph import Kind, cli, scenes
from warp_sph.io import read_snapshot
from warp_sph.snapshot import FIELD, FIELDS

# dam_break_2d needs resolution >= 16: below it the wall layers (ceil(R/dx) = 4 layers) stick out of the domain the
# scene sets (0.5 a around the tank).
RES = "16"
TINY = ["--device", "cpu", "--resolution", RES, "--t-end", "0.002", "--output-every", "0.001"]

SNAPSHOT_ATTRS = ("format_version", "time", "step", "dim", "dx", "h", "scene", "model", "domain_lo", "domain_hi",
                  "period", "gravity", "n_fluid", "n_wall", "output_index")
SNAPSHOT_DATASETS = tuple(f.name for f in FIELDS if f.written_by == "run")  # the table of warp_sph/snapshot.py
SUMMARY_KEYS = ("status", "scene", "device", "device_name", "dim", "particles", "steps", "simulated_time",
                "wall_seconds", "particle_steps_per_second", "model", "scene_info", "metrics", "snapshots")


def run_cli(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _cuda_available():
    import warp as wp

    from warp_sph.device import init_warp

    init_warp()
    return wp.is_cuda_available()


# ---------------------------------------------------------------------------------------------- list
def test_list_prints_every_scene(capsys):
    rc, out, err = run_cli(capsys, "list")
    assert rc == 0, err
    for name, desc, res, t_end in scenes.describe():
        line = next(l for l in out.splitlines() if l.startswith(name + " "))
        assert desc in line
        assert f"resolution {res}" in line
        assert f"t_end {t_end:.4g}" in line
    assert "parameters: a=0.05715" in out  # dam_break_2d's scene parameters, for --set


# ---------------------------------------------------------------------------------------------- run
def test_run_writes_summary_and_snapshots(tmp_path, capsys):
    out_dir = tmp_path / "out"
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", *TINY, "--out", str(out_dir),
                           "--set", "tank_length=4", "--set", "C_S=0")
    assert rc == 0, err
    assert "Traceback" not in err
    # the line printed before the run
    pre = out.splitlines()[0]
    scene = scenes.load("dam_break_2d", resolution=16, tank_length=4.0).build()
    for piece in ("dam_break_2d", f"{scene.n_fluid} fluid", f"{scene.n_wall} wall", f"dx={scene.dx:.4g}",
                  f"h={scene.h:.4g}", f"c0={scene.model.c0:.4g}", "device cpu", "steps"):
        assert piece in pre, (piece, pre)

    summary = json.loads((out_dir / "summary.json").read_text())
    for k in SUMMARY_KEYS:
        assert k in summary, k
    assert summary["status"] == "ok"
    assert summary["scene"] == "dam_break_2d"
    assert summary["device"] == "cpu" and summary["device_name"]
    assert summary["dim"] == 2
    assert summary["particles"]["fluid"] == scene.n_fluid and summary["particles"]["wall"] == scene.n_wall
    assert summary["steps"] > 0
    assert summary["simulated_time"] == pytest.approx(0.002, rel=1e-6)
    assert summary["wall_seconds"] > 0 and summary["particle_steps_per_second"] > 0
    # --set: a Model field and a scene parameter
    assert summary["model"]["C_S"] == 0.0
    assert summary["model"]["density_diffusion"] == "les" and summary["model"]["c0"] == pytest.approx(scene.model.c0)
    assert summary["scene_info"]["tank_length"] == pytest.approx(4 * 0.05715)
    # scene metrics at t = 0, 1 ms, 2 ms
    assert [m["time"] for m in summary["metrics"]] == pytest.approx([0.0, 0.001, 0.002], abs=1e-9)
    assert all("Z" in m for m in summary["metrics"])

    assert summary["snapshots"] == ["snapshot_00000.h5", "snapshot_00001.h5", "snapshot_00002.h5"]
    n = scene.n
    for i, name in enumerate(summary["snapshots"]):
        path = out_dir / name
        with h5py.File(path, "r") as f:
            for a in SNAPSHOT_ATTRS:
                assert a in f.attrs, (name, a)
            for d in SNAPSHOT_DATASETS:
                assert d in f and f[d].dtype == np.dtype(FIELD[d].dtype), (name, d)
        snap = read_snapshot(str(path))
        assert snap["format_version"] == 1
        assert snap["scene"] == "dam_break_2d" and snap["dim"] == 2 and snap["output_index"] == i
        assert snap["time"] == pytest.approx(0.001 * i, abs=1e-9)
        assert snap["x"].shape == (n, 2) and snap["x"].dtype == np.float32
        assert snap["v"].shape == (n, 2) and snap["shift_velocity"].shape == (n, 2)
        assert snap["x_full"].shape == (n, 3)
        assert snap["rho"].dtype == np.float64 and snap["rho"].shape == (n,)
        assert snap["kind"].dtype == np.int32 and np.count_nonzero(snap["kind"] == Kind.FLUID) == scene.n_fluid
        assert int(snap["n_fluid"]) == scene.n_fluid and int(snap["n_wall"]) == scene.n_wall
        assert snap["model"]["C_S"] == 0.0
        assert np.all(np.isfinite(snap["x"])) and np.all(np.isfinite(snap["p"]))
        np.testing.assert_allclose(snap["rho"], 1000.0 + snap["rho_perturbation"].astype(np.float64))
    assert not [f for f in os.listdir(out_dir) if f.endswith(".tmp")]


def test_run_defaults_out_dir_and_quiet(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", *TINY, "--quiet")
    assert rc == 0, err
    assert out == "" and err == ""
    summary = json.loads((tmp_path / "runs" / "dam_break_2d" / "summary.json").read_text())
    assert summary["status"] == "ok"


def test_module_entry_point_reports_one_line_error():
    """`python -m warp_sph.cli` (what the console script runs): exit code and the one-line message."""
    p = subprocess.run([sys.executable, "-m", "warp_sph.cli", "run", "no_such_scene"], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [p.stderr.strip()]
    assert p.stderr.startswith("warp-sph: error: ") and "no_such_scene" in p.stderr


def test_set_splits_model_fields_and_scene_parameters():
    model, params = cli.split_settings("dam_break_2d", [
        "C_S=0", "mu=2e-3", "integrator=rk2", "free_surface=off", "rho_ratio_bounds=0.5,2", "dt_max=none",
        "shifting=none", "density_diffusion=none", "tank_length=4", "g=9", "a=0.05",
    ])
    # mu is both a Model field and a dam_break_2d parameter: the Model field wins; "none" is a value of the choice
    # fields shifting and density_diffusion, and None for the optional numbers
    assert model == {"C_S": 0.0, "mu": 2e-3, "integrator": "rk2", "free_surface": False,
                     "rho_ratio_bounds": (0.5, 2.0), "dt_max": None, "shifting": "none", "density_diffusion": "none"}
    assert params == {"tank_length": 4, "g": 9, "a": 0.05}
    assert type(params["g"]) is int


@pytest.mark.parametrize("text, value", [("3", 3), ("-2", -2), ("2.5", 2.5), ("1e-3", 1e-3), ("yes", True),
                                         ("Off", False), ("0.4,0.6,0.6", (0.4, 0.6, 0.6)), ("hello", "hello"),
                                         ("a,b", "a,b")])
def test_scene_value_parsing(text, value):
    assert cli.parse_scene_value(text) == value


# ---------------------------------------------------------------------------------------------- errors
def _bad_files(tmp_path):
    garbage = tmp_path / "garbage.h5"
    garbage.write_bytes(b"this is not an HDF5 file\x00\x01\x02" * 10)
    truncated = tmp_path / "truncated.h5"
    with h5py.File(truncated, "w") as f:
        f.create_dataset("x", data=np.zeros(1000))
    truncated.write_bytes(truncated.read_bytes()[:700])
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f.create_dataset("temperature", data=np.zeros(3))
    return {"garbage": str(garbage), "truncated": str(truncated), "foreign": str(foreign)}


ERROR_CASES = [
    # (argv after "run", text the message must contain)
    (["no_such_scene"], "no_such_scene"),
    (["dam_break_2d", "--device", "tpu"], "tpu"),
    (["dam_break_2d", "--device", "cuda:x"], "cuda:x"),
    (["dam_break_2d", "--resolution", "-3"], "--resolution"),
    (["dam_break_2d", "--resolution", "0"], "--resolution"),
    (["dam_break_2d", "--resolution", "many"], "--resolution"),
    (["dam_break_2d", "--t-end", "-1"], "--t-end"),
    (["dam_break_2d", "--t-end", "nan"], "--t-end"),
    (["dam_break_2d", "--output-every", "-0.1"], "--output-every"),
    (["dam_break_2d", "--output-every", "0"], "--output-every"),
    (["dam_break_2d", "--set", "nonexistent=1"], "nonexistent"),
    (["dam_break_2d", "--set", "noequals"], "noequals"),
    (["dam_break_2d", "--set", "cfl_acoustic=5"], "cfl_acoustic"),
    (["dam_break_2d", "--set", "cfl_acoustic=fast"], "cfl_acoustic"),
    (["dam_break_2d", "--set", "integrator=leapfrog"], "integrator"),
    (["dam_break_2d", "--set", "a=abc"], "a='abc'"),  # a scene parameter of the wrong type
    (["slug_impact_2d", "--set", "speed=-4"], "speed"),
    (["slug_impact_2d", "--set", "tank_length=1"], "tank_length"),
    (["dam_break_2d", "--set", "surface_band=wide"], "surface_band"),
    (["dam_break_2d", "--perf", "neigbour_list=true"], "neighbour_list"),  # a misspelt speed setting: the hint
    (["dam_break_2d", "--perf", "verlet_skin=wide"], "verlet_skin"),
    (["dam_break_2d", "--perf", "verlet_skin=3"], "verlet_skin"),  # out of range, checked by Performance
    (["dam_break_2d", "--perf", "noequals"], "noequals"),
    (["dam_break_2d", "--restart", "/nonexistent.h5"], "/nonexistent.h5"),
    (["dam_break_2d", "--restart", "{garbage}"], "garbage.h5"),
    (["dam_break_2d", "--restart", "{truncated}"], "truncated.h5"),
    (["dam_break_2d", "--restart", "{foreign}"], "foreign.h5"),
]


@pytest.mark.parametrize("argv, needle", ERROR_CASES, ids=[" ".join(a) for a, _ in ERROR_CASES])
def test_config_errors_are_one_line(tmp_path, capsys, argv, needle):
    files = _bad_files(tmp_path)
    argv = [a.format(**files) for a in argv]
    extra = [] if "--device" in argv else ["--device", "cpu"]
    rc, out, err = run_cli(capsys, "run", *argv, *extra, "--out", str(tmp_path / "out"))
    assert rc == 2, (out, err)
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("warp-sph: error: ")
    assert needle in lines[0]


def test_perf_settings_reach_the_solver(tmp_path, capsys, monkeypatch):
    """--perf KEY=VALUE builds the warp_sph.Performance the run uses (here the Verlet list on the CPU, off by default)."""
    seen = {}
    plain = ws.Simulation.__init__

    def spy(self, *args, **kw):
        seen["performance"] = kw.get("performance")
        plain(self, *args, **kw)

    monkeypatch.setattr(ws.Simulation, "__init__", spy)
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", *TINY, "--out", str(tmp_path / "o"), "--quiet",
                           "--perf", "neighbour_list=true", "--perf", "verlet_skin=0.2", "--perf", "max_neighbours=none")
    assert rc == 0, err
    p = seen["performance"]
    assert (p.neighbour_list, p.verlet_skin, p.max_neighbours) == (True, 0.2, None)


def test_cuda_requested_without_gpu(tmp_path, capsys):
    if _cuda_available():
        pytest.skip("a CUDA device is present")
    for dev in ("cuda", "cuda:1"):
        rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", dev, "--out", str(tmp_path))
        assert rc == 2
        assert "Traceback" not in err
        assert len(err.strip().splitlines()) == 1 and f"'{dev}'" in err and "no CUDA device" in err


@pytest.mark.parametrize("argv", [[], ["frobnicate"], ["run"], ["run", "dam_break_2d", "--bogus"],
                                  ["list", "extra"], ["validate", "--device"]])
def test_usage_errors_exit_2(capsys, argv):
    rc, out, err = run_cli(capsys, *argv)
    assert rc == 2
    assert "Traceback" not in err and "error:" in err


def test_help_exits_0(capsys):
    rc, out, err = run_cli(capsys, "run", "--help")
    assert rc == 0 and "--restart" in out


def test_unwritable_out_dir(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", *TINY, "--out", str(blocker / "sub"))
    assert rc == 2 and "--out" in err and len(err.strip().splitlines()) == 1


# ---------------------------------------------------------------------------------------------- blow-up
def test_cfl_unsafe_fixed_dt_is_refused(tmp_path, capsys):
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--resolution", RES, "--t-end", "0.1",
                           "--set", "dt=0.01", "--out", str(tmp_path / "out"))
    assert rc == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "Model.dt=0.01 s is CFL-unsafe" in err and "dt_unsafe" in err, err
    assert not (tmp_path / "out" / "snapshot_00000.h5").exists()


def test_blow_up_exits_3_and_keeps_last_good(tmp_path, capsys):
    out_dir = tmp_path / "out"
    # a fixed dt ~10x the acoustic limit bypasses the adaptive step (dt_unsafe: run it anyway): the column explodes
    # in the first steps
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--resolution", RES, "--t-end", "0.1",
                           "--set", "dt=0.01", "--set", "dt_unsafe=true", "--out", str(out_dir))
    assert rc == 3, err
    assert "Traceback" not in err
    assert "blew up" in err
    assert "flag(s) (particle-steps since the last check); first #" in err  # names the particle: index, position, velocity, density ratio
    assert "last_good.h5" in err
    snap = read_snapshot(str(out_dir / "last_good.h5"))
    assert snap["scene"] == "dam_break_2d"
    assert np.all(np.isfinite(snap["x"])) and np.all(np.isfinite(snap["v"]))
    ratio = snap["rho"][snap["kind"] == Kind.FLUID] / 1000.0
    assert np.all((ratio > 0.8) & (ratio < 1.25))
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["status"] == "blew_up"
    assert "blew up" in summary["message"] and summary["last_good_snapshot"] == "last_good.h5"
    assert summary["simulated_time"] == pytest.approx(float(snap["time"]))


def test_interrupt_writes_summary(tmp_path, capsys, monkeypatch):
    def interrupted(self, *a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(ws.Simulation, "run", interrupted)
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", *TINY, "--out", str(tmp_path))
    assert rc == 130
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "interrupted"


# ---------------------------------------------------------------------------------------------- validate
def _fake_validation(monkeypatch, results):
    calls = []
    mod = types.ModuleType("warp_sph.validation")

    def run_cases(cases=None, device="cpu", quick=False):
        calls.append((cases, device, quick))
        return results

    mod.run_cases = run_cases
    monkeypatch.setitem(sys.modules, "warp_sph.validation", mod)
    return calls


def test_validate_all_pass(capsys, monkeypatch):
    calls = _fake_validation(monkeypatch, [
        {"case": "hydrostatic", "passed": True, "metrics": {"bottom_pressure_ratio": 0.999},
         "tolerances": {"bottom_pressure_ratio": 0.01}},
        {"case": "poiseuille", "passed": True, "metrics": {"error": 0.01},
         "checks": [{"check": "steady error", "value": 0.01, "op": "<", "limit": 0.02, "ok": True}]},
    ])
    rc, out, err = run_cli(capsys, "validate", "hydrostatic", "poiseuille", "--device", "cpu", "--quick")
    assert rc == 0, err
    assert calls == [(["hydrostatic", "poiseuille"], "cpu", True)]
    assert "hydrostatic" in out and "PASS" in out and "bottom_pressure_ratio = 0.999 (tolerance 0.01)" in out
    assert "steady error = 0.01 (need < 0.02)" in out and "2/2 passed" in out


def test_validate_failure_exits_1(capsys, monkeypatch):
    calls = _fake_validation(monkeypatch, [
        {"case": "dam_break", "passed": False, "metrics": {"front_error": 0.3}, "tolerances": {"front_error": 0.1}},
        {"case": "hydrostatic", "passed": True, "metrics": {}, "tolerances": {}},
    ])
    rc, out, err = run_cli(capsys, "validate", "--device", "cpu")
    assert rc == 1
    assert calls == [(None, "cpu", False)]  # no CASE: all of them
    assert "FAIL" in out and "1/2 passed" in out


def test_validate_without_module(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "warp_sph.validation", None)  # import raises ImportError
    rc, out, err = run_cli(capsys, "validate", "--device", "cpu")
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and "warp_sph.validation" in err


def test_validate_bad_device(capsys):
    rc, out, err = run_cli(capsys, "validate", "--device", "tpu")
    assert rc == 2 and "tpu" in err and "Traceback" not in err


@pytest.mark.parametrize("name,res,model,limit", [
    ("poiseuille_2d", 20, {}, "viscous"),  # Re = 0.025: the molecular viscous limit sets dt, not the acoustic one
    # air-water, the default impedance interface: c0 of the fastest phase, the air (docs/model.md#time-step)
    ("two_layer_hydrostatic_2d", 10, {}, "acoustic"),
    # air-water under the paper's sum: the light-heavy pair speed, 29 c0_w
    ("two_layer_hydrostatic_2d", 10, {"interface_pressure": "switch"}, "pair"),
    ("dam_break_2d", 16, {"density_diffusion": "classical", "delta": 1.0}, "density-diffusion"),
])
def test_run_banner_dt_estimate_is_the_limit_the_solver_takes(name, res, model, limit):
    """The banner's pre-run dt (and step count) is the limit the device computes at step 1, for a scene limited by each
    of the limits known before the run (a user budgeting a run reads it): docs/model.md#time-step formulas, checked here
    by hand and against the device's dt_limits."""
    scene = scenes.load(name, resolution=res, model=model)
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    m, h = sim.model, float(sim.solver.prm.h)
    from types import SimpleNamespace

    from warp_sph.resolve import resolve

    dt, what = resolve(m, SimpleNamespace(h=h)).dt_estimate
    pair = limit == "pair"  # the acoustic limit at the light-heavy pair speed
    limit = "acoustic" if pair else limit
    assert what == f"{limit} limit"
    c_pair = max(c * (r1 / r2) ** 0.5 for r1, c, _, _ in m.phase_constants() for r2, _, _, _ in m.phase_constants())
    by_hand = {  # the formulas of docs/model.md#time-step, written out for each case's limit
        "viscous": m.cfl_visc * h * h / (m.mu / m.rho0),
        "acoustic": m.cfl_acoustic * h / (c_pair if pair else max(c for _, c, _, _ in m.phase_constants())),
        "density-diffusion": m.cfl_delta * h / (m.delta * m.c0),
    }[limit]
    assert dt == pytest.approx(by_hand, rel=1e-6)
    sim.advance(1)
    on_device = sim.dt_limits()
    assert min(on_device, key=on_device.get) == limit
    assert on_device[limit] == pytest.approx(dt, rel=1e-3)  # float32 on the device; starting at rest: |u| ~ 0
