"""Restart from an HDF5 snapshot reproduces an uninterrupted run bit for bit (CPU), and snapshot writes are atomic."""
import json
import os
import signal

import h5py
import numpy as np
import pytest

import warp_sph as ws
from warp_sph import cli, scenes
from warp_sph.io import hdf5, read_snapshot

SCENE, RES = "hydrostatic_2d", 10


@pytest.fixture
def alarm():
    """Fail instead of hanging if a run loop never reaches its target."""

    def boom(*_):
        raise TimeoutError("the run did not finish within 120 s")

    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(120)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def _sim(out_dir, restart=None):
    return ws.Simulation(scenes.load(SCENE, resolution=RES), device="cpu", out_dir=str(out_dir), quiet=True,
                         restart=restart)


def _interval(sim, n_steps=20):
    m = sim.model
    return n_steps * m.cfl_acoustic * sim.pset.h / m.c0  # ~20 steps (the acoustic estimate; dt may be smaller)


def _assert_same_state(a, b):
    for k in ("x", "v", "rho", "rho_perturbation"):
        assert np.array_equal(a[k], b[k]), k
    assert a["time"] == b["time"] and a["step"] == b["step"]


def test_restart_is_bitwise_identical(tmp_path, alarm):
    straight = _sim(tmp_path / "straight")
    T = _interval(straight)
    straight.run(2 * T, output_every=T)
    ref = straight.snapshot()

    first = _sim(tmp_path / "split")
    first.run(T, output_every=T)
    assert [os.path.basename(p) for p in first.snapshot_files] == ["snapshot_00000.h5", "snapshot_00001.h5"]
    half = first.snapshot_files[-1]
    t_half = read_snapshot(half)["time"]

    second = _sim(tmp_path / "split", restart=half)
    assert second.time == t_half and second.step_count == first.step_count
    second.run(2 * T, output_every=T)
    _assert_same_state(ref, second.snapshot())
    # the restart continues the numbering in the same folder instead of overwriting snapshot_00000.h5 (t = 0)
    assert [os.path.basename(p) for p in second.snapshot_files] == ["snapshot_00002.h5"]
    assert read_snapshot(str(tmp_path / "split" / "snapshot_00000.h5"))["time"] == 0.0
    _assert_same_state(read_snapshot(str(tmp_path / "straight" / "snapshot_00002.h5")),
                       read_snapshot(str(tmp_path / "split" / "snapshot_00002.h5")))
    # the restarted run records the total step count, and its own steps separately
    s = second.summary()
    assert s["steps"] == straight.step_count and s["steps_this_run"] == straight.step_count - first.step_count
    assert s["status"] == "ok"


def test_restart_just_below_an_output_time(tmp_path, alarm):
    """A snapshot whose time lies within the 'reached' tolerance below k*every resumes with output k+1 (it used to
    aim at output k again, find it reached with no non-zero dt seen yet, and loop for ever)."""
    sim = _sim(tmp_path / "a")
    T = _interval(sim, 10)
    sim.run(T, output_every=T)
    path = sim.snapshot_files[-1]
    dt = float(sim.solver.scratch.dt_limits.numpy().min())  # the adaptive dt (the last step was clamped to T)
    with h5py.File(path, "r+") as f:
        f.attrs["time"] = T - 0.5e-6 * dt
    again = _sim(tmp_path / "a", restart=path)
    again.run(2 * T, output_every=T)
    assert [os.path.basename(p) for p in again.snapshot_files] == ["snapshot_00002.h5"]
    assert again.time == pytest.approx(2 * T, rel=1e-9)


def test_collapsed_time_step_is_reported_not_a_hang(tmp_path, alarm):
    """dt = 0 from the device with the output time far away (here: the acoustic CFL number zeroed behind the Model's
    back) used to spin for ever; now it is a SimulationBlowUp naming the limits, with last_good.h5 kept."""
    sim = _sim(tmp_path)
    sim.solver.prm.cfl_ac = 0.0
    with pytest.raises(ws.SimulationBlowUp, match="time step collapsed to 0") as e:
        sim.run(0.05, output_every=0.01)
    assert "acoustic 0 s" in str(e.value)
    assert sim.summary()["status"] == "blew_up"
    assert read_snapshot(str(tmp_path / "last_good.h5"))["time"] == 0.0


def test_cli_restart_matches_straight_run(tmp_path, capsys, alarm):
    common = ["--device", "cpu", "--resolution", "16", "--output-every", "0.001", "--quiet"]
    assert cli.main(["run", "dam_break_2d", *common, "--t-end", "0.002", "--out", str(tmp_path / "a")]) == 0
    assert cli.main(["run", "dam_break_2d", *common, "--t-end", "0.001", "--out", str(tmp_path / "b")]) == 0
    snap1 = str(tmp_path / "b" / "snapshot_00001.h5")
    assert cli.main(["run", "dam_break_2d", *common, "--t-end", "0.002", "--out", str(tmp_path / "b"),
                     "--restart", snap1]) == 0
    _assert_same_state(read_snapshot(str(tmp_path / "a" / "snapshot_00002.h5")),
                       read_snapshot(str(tmp_path / "b" / "snapshot_00002.h5")))
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    # a restart in the run's own folder appends to its summary: it covers the whole run
    assert summary["status"] == "ok"
    assert summary["snapshots"] == ["snapshot_00000.h5", "snapshot_00001.h5", "snapshot_00002.h5"]
    capsys.readouterr()

    # restart misuse: each a one-line ConfigError naming the problem
    bad = [
        (["--t-end", "0.0005", "--restart", snap1], "--t-end"),
        (["--t-end", "0.003", "--restart", snap1, "--set", "C_S=-1"], "C_S"),
        (["--t-end", "0.003", "--restart", snap1, "--resolution", "20"], "dx="),
    ]
    for extra, needle in bad:
        argv = ["run", "dam_break_2d", "--device", "cpu", "--quiet", "--out", str(tmp_path / "c")] + extra
        if "--resolution" not in extra:
            argv += ["--resolution", "16"]
        rc = cli.main(argv)
        out, err = capsys.readouterr()
        assert rc == 2, (extra, err)
        assert len(err.strip().splitlines()) == 1 and needle in err and "Traceback" not in err
    rc = cli.main(["run", "hydrostatic_2d", "--device", "cpu", "--quiet", "--t-end", "1", "--restart", snap1,
                   "--out", str(tmp_path / "c")])
    out, err = capsys.readouterr()
    assert rc == 2 and "dam_break_2d" in err and "hydrostatic_2d" in err

    # --set on a restart changes the snapshot's model (and says so); the result differs from the straight run
    assert cli.main(["run", "dam_break_2d", *common[:-1], "--t-end", "0.002", "--out", str(tmp_path / "d"),
                     "--restart", snap1, "--set", "C_S=0.18"]) == 0
    out, _ = capsys.readouterr()
    assert "model stored in the snapshot" in out and "C_S=0.18" in out
    summary = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert summary["model"]["C_S"] == 0.18
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["model"]["C_S"] == 0.0


def test_restart_model_changes_only_with_a_restart(tmp_path):
    sim = _sim(tmp_path)
    path = str(tmp_path / "snap.h5")
    sim.save(path)
    scene = scenes.load(SCENE, resolution=RES)
    changed = ws.Simulation(scene, device="cpu", quiet=True, restart=path, restart_model={"lambda_candidate": 0.9})
    assert changed.model.lambda_candidate == 0.9 and changed.model.C_S == sim.model.C_S
    with pytest.raises(ws.ConfigError, match="needs restart"):
        ws.Simulation(scene, device="cpu", quiet=True, restart_model={"lambda_candidate": 0.9})
    with pytest.raises(ws.ConfigError, match="unknown Model field"):
        ws.Simulation(scene, device="cpu", quiet=True, restart=path, restart_model={"lambda_cand": 0.9})
    with pytest.raises(ws.ConfigError, match="lambda_candidate"):
        ws.Simulation(scene, device="cpu", quiet=True, restart=path, restart_model={"lambda_candidate": -1.0})


def test_restart_into_another_scene_or_resolution_is_refused(tmp_path):
    """Through the API as through the CLI: the scene supplies the metrics (and open-boundary geometry) of the
    continued run, so a snapshot of another scene, or of the same scene at another dx, is a ConfigError naming both."""
    sim = _sim(tmp_path)
    path = str(tmp_path / "snap.h5")
    sim.save(path)
    with pytest.raises(ws.ConfigError, match=f"scene '{SCENE}', not 'taylor_green_2d'"):
        ws.Simulation(scenes.load("taylor_green_2d", resolution=16), device="cpu", quiet=True, restart=path)
    with pytest.raises(ws.ConfigError, match=r"dx=0\.1 m but scene 'hydrostatic_2d' has dx=0\.05 m"):
        ws.Simulation(scenes.load(SCENE, resolution=2 * RES), device="cpu", quiet=True, restart=path)
    again = ws.Simulation(scenes.load(SCENE, resolution=RES), device="cpu", quiet=True, restart=path)
    assert again.time == sim.time and again.n_fluid == sim.n_fluid


def test_incomplete_snapshot_is_a_config_error(tmp_path):
    sim = _sim(tmp_path)
    path = str(tmp_path / "snap.h5")
    sim.save(path)
    with h5py.File(path, "r+") as f:
        del f["mass"]
    with pytest.raises(ws.ConfigError, match="snap.h5"):
        _sim(tmp_path, restart=path)


# ---------------------------------------------------------------------------------------------- atomic writes
def _snap():
    return {"time": 0.5, "step": 3, "dim": 2, "x": np.zeros((4, 2), np.float32), "x_full": np.zeros((4, 3), np.float32)}


def _leftovers(d):
    return [f for f in os.listdir(d) if f.endswith(".tmp")]


@pytest.mark.parametrize("exc", [OSError("disk full"), KeyboardInterrupt()])
def test_interrupted_h5_write_leaves_nothing(tmp_path, monkeypatch, exc):
    target = tmp_path / "snapshot_00000.h5"
    real_file = h5py.File

    class Failing:  # opens the real (in-memory) file, writes part of it, then fails
        def __init__(self, name, mode, **kw):
            self.f = real_file(name, mode, **kw)

        def __enter__(self):
            self.f.create_dataset("partial", data=np.zeros(100))
            raise exc

        def __exit__(self, *a):
            self.f.close()

    monkeypatch.setattr(hdf5.h5py, "File", Failing)
    with pytest.raises(type(exc)):
        hdf5.write_snapshot(str(target), _snap(), "{}")
    assert not target.exists()
    assert _leftovers(tmp_path) == []


def test_failed_replace_keeps_previous_file(tmp_path, monkeypatch):
    target = tmp_path / "snapshot_00000.h5"
    hdf5.write_snapshot(str(target), _snap(), json.dumps(ws.Model(c0=10.0).to_dict()))
    before = target.read_bytes()

    def failing_replace(src, dst):
        raise OSError("interrupted")

    monkeypatch.setattr(hdf5.os, "replace", failing_replace)
    newer = dict(_snap(), time=9.0)
    with pytest.raises(OSError):
        hdf5.write_snapshot(str(target), newer, "{}")
    with pytest.raises(OSError):
        hdf5.atomic_write_json(str(tmp_path / "summary.json"), {"a": 1})
    assert target.read_bytes() == before  # the old snapshot is intact, not half overwritten
    assert not (tmp_path / "summary.json").exists()
    assert _leftovers(tmp_path) == []
    monkeypatch.undo()
    assert read_snapshot(str(target))["time"] == 0.5


def test_snapshot_file_permissions_follow_umask(tmp_path):
    old = os.umask(0o022)
    try:
        target = tmp_path / "s.h5"
        hdf5.write_snapshot(str(target), _snap(), "{}")
        hdf5.atomic_write_json(str(tmp_path / "s.json"), {})
    finally:
        os.umask(old)
    assert (target.stat().st_mode & 0o777) == 0o644
    assert ((tmp_path / "s.json").stat().st_mode & 0o777) == 0o644


@pytest.mark.parametrize("scene,res", [("rotating_patch_2d", 10), ("elliptic_drop_2d", 8)])
def test_restarted_run_reports_the_same_metrics(tmp_path, alarm, scene, res):
    # metrics measured against the initial state (L_z(0), the core's ids; the drop's initial moments) take it from
    # the scene as built, not from the first snapshot a run sees, which after a restart is the restart time
    def sim(out, restart=None):
        return ws.Simulation(scenes.load(scene, resolution=res), device="cpu", out_dir=str(tmp_path / out),
                             quiet=True, restart=restart)

    straight = sim("straight")
    T = _interval(straight)
    straight.run(2 * T, output_every=T)
    first = sim("split")
    first.run(T, output_every=T)
    second = sim("split", restart=first.snapshot_files[-1])
    second.run(2 * T, output_every=T)
    a, b = straight.metrics_history[-1], second.metrics_history[-1]
    assert a["time"] == b["time"]
    for k, v in a.items():
        assert v == b[k] or (isinstance(v, float) and np.isnan(v) and np.isnan(b[k])), k
