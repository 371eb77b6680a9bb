"""Long runs in pieces and the rules of an output folder: a run stopped at its wall
limit and resumed, twice, writes the same snapshots bit for bit as the uninterrupted run; a resumed run keeps its
scene, resolution, parameters, model and output times; a new run refuses a folder holding another run unless told
to overwrite it; one process at a time writes to a folder.

The wall limit is made deterministic by a fake clock (warp_sph.simulation.wall_clock, read once per host check):
each reading advances it by one second."""
import itertools
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import cli, scenes
from warp_sph.io import read_snapshot
from warp_sph.io.run_dir import LOCK, RunLock

DAM = ["dam_break_2d", "--device", "cpu", "--resolution", "16", "--quiet"]


def run_cli(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def fake_clock(monkeypatch):
    ticks = itertools.count()
    monkeypatch.setattr(ws.simulation, "wall_clock", lambda: float(next(ticks)))


def _snapshots(d):
    return sorted(f for f in os.listdir(d) if f.startswith("snapshot_"))


def _assert_same_series(a, b):
    """Same snapshot files, each with identical positions, velocities, density perturbations, time and step."""
    assert _snapshots(a) == _snapshots(b)
    for f in _snapshots(a):
        sa, sb = read_snapshot(os.path.join(a, f)), read_snapshot(os.path.join(b, f))
        for k in ("x", "v", "rho_perturbation", "kind", "id"):
            assert np.array_equal(sa[k], sb[k]), (f, k)
        assert sa["time"] == sb["time"] and sa["step"] == sb["step"], f


def test_cli_run_in_three_pieces_equals_the_uninterrupted_run(tmp_path, capsys, fake_clock):
    a, b = str(tmp_path / "a"), str(tmp_path / "b")
    times = ["--t-end", "0.006", "--output-every", "0.002"]
    assert run_cli(capsys, "run", *DAM, *times, "--out", a)[0] == 0
    # with the fake clock: command start 0, limit read 1 (1 s left), run start 2, first check 3 = the deadline
    rc, out, err = run_cli(capsys, "run", *DAM, *times, "--out", b, "--wall-limit", "2")
    assert rc == 0, err
    assert os.path.isfile(os.path.join(b, "checkpoint.h5"))
    first = json.loads(open(os.path.join(b, "summary.json")).read())
    assert first["status"] == "wall_limit" and first["checkpoint"] == "checkpoint.h5"
    assert first["simulated_time"] < 0.006
    pieces = 1
    while json.loads(open(os.path.join(b, "summary.json")).read())["status"] == "wall_limit":
        rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--quiet", "--out", b, "--resume",
                               "--wall-limit", "2")
        assert rc == 0, err
        pieces += 1
        assert pieces < 10
    assert pieces >= 3
    _assert_same_series(a, b)
    assert not os.path.exists(os.path.join(b, "checkpoint.h5"))  # the restart file is not an output
    sa = json.loads(open(os.path.join(a, "summary.json")).read())
    sb = json.loads(open(os.path.join(b, "summary.json")).read())
    # the summary covers the whole run: every output's metrics, all snapshots, the total steps, each piece
    assert sb["status"] == "ok" and sb["steps"] == sa["steps"] and sb["simulated_time"] == sa["simulated_time"]
    assert sb["metrics"] == sa["metrics"] and sb["snapshots"] == sa["snapshots"]
    assert [p["status"] for p in sb["pieces"]] == ["wall_limit"] * (pieces - 1) + ["ok"]
    assert sum(p["steps"] for p in sb["pieces"]) == sa["steps"]
    assert sb["pieces"][0]["t_start"] == 0.0 and sb["pieces"][-1]["t"] == sa["simulated_time"]
    for p, q in itertools.pairwise(sb["pieces"]):
        assert q["t_start"] == p["t"] and q["steps_start"] == p["steps_start"] + p["steps"]
    assert sb["wall_seconds"] == pytest.approx(sum(p["wall_seconds"] for p in sb["pieces"]))

    # a finished run: said so, exit 0, nothing written
    before = {f: os.path.getmtime(os.path.join(b, f)) for f in os.listdir(b)}
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--out", b, "--resume")
    assert rc == 0 and "finished" in out, (out, err)
    assert {f: os.path.getmtime(os.path.join(b, f)) for f in os.listdir(b)} == before

    # a change of the run's scene, resolution, parameters, model or output times is refused, naming it
    for extra, needle in ((["--set", "C_S=0.1"], "C_S"), (["--set", "tank_length=4"], "tank_length"),
                          (["--resolution", "20"], "--resolution"), (["--output-every", "0.001"], "--output-every")):
        rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--out", b, "--resume",
                               "--t-end", "0.008", *extra)
        assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1, (extra, err)
    rc, out, err = run_cli(capsys, "run", "hydrostatic_2d", "--device", "cpu", "--out", b, "--resume")
    assert rc == 2 and "dam_break_2d" in err and "hydrostatic_2d" in err

    # a larger --t-end continues it
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--quiet", "--out", b, "--resume",
                           "--t-end", "0.008")
    assert rc == 0, err
    sb = json.loads(open(os.path.join(b, "summary.json")).read())
    assert sb["simulated_time"] == pytest.approx(0.008) and sb["snapshots"][-1] == "snapshot_00004.h5"
    assert [m["time"] for m in sb["metrics"]] == pytest.approx([0.0, 0.002, 0.004, 0.006, 0.008])


def test_wall_limit_message_names_the_resume_command(tmp_path, capsys, fake_clock):
    out_dir = str(tmp_path / "r")
    rc, out, err = run_cli(capsys, "run", *DAM[:-1], "--t-end", "0.004", "--out", out_dir, "--wall-limit", "2")
    assert rc == 0, err
    line = next(l for l in out.splitlines() if "stopped at the wall limit" in l)
    assert f"resume with: warp-sph run dam_break_2d --out {out_dir} --resume" in line


def _channel(out_dir, **kw):
    return ws.Simulation(scenes.load("channel_2d", resolution=8), device="cpu", quiet=True, check_every=3,
                         out_dir=str(out_dir), **kw)


def test_api_pieces_with_open_boundaries_equal_the_uninterrupted_run(tmp_path, fake_clock):
    """Inlet and outlet convert and delete particles at the host checks: the pieces must check at the same steps
    (the last step's dt is in the checkpoint) and spawn the same ids.  The fake clock stops each piece after two
    checks, between output times."""
    t_end, every = 0.3, 0.1
    _channel(tmp_path / "a").run(t_end, every)
    sim = _channel(tmp_path / "b")
    sim.run(t_end, every, wall_limit=2)
    stops = []
    while sim.status == "wall_limit":
        stops.append(sim.time)
        sim.write_summary()
        sim = _channel(tmp_path / "b", resume=True)
        assert sim.resumed_from.endswith("checkpoint.h5")
        sim.run(t_end, every, wall_limit=2)
    assert sim.status == "ok" and len(stops) >= 2
    assert any(abs(t / every - round(t / every)) > 1e-3 for t in stops)  # some stops between output times
    _assert_same_series(str(tmp_path / "a"), str(tmp_path / "b"))


def test_api_resume_refuses_another_model_and_output_times(tmp_path, fake_clock):
    sim = _channel(tmp_path)
    sim.run(0.3, 0.1, wall_limit=2)
    assert sim.status == "wall_limit"
    scene = scenes.load("channel_2d", resolution=8, model={"C_S": 0.1})
    with pytest.raises(ws.ConfigError, match="C_S"):
        ws.Simulation(scene, device="cpu", quiet=True, out_dir=str(tmp_path), resume=True)
    with pytest.raises(ws.ConfigError, match="output_every"):
        _channel(tmp_path, resume=True).run(0.3, 0.05)
    with pytest.raises(ws.ConfigError, match="resume=True"):
        ws.Simulation(scenes.load("channel_2d", resolution=8), device="cpu", quiet=True, resume=True)


# ---------------------------------------------------------------------------------------------- folder rules
def test_new_run_into_a_folder_holding_another_run(tmp_path, capsys):
    """The second run used to overwrite the first's snapshots 0..n and keep the rest, listed in the
    XDMF (and drawn by `render --frames last`)."""
    old = str(tmp_path / "old")
    assert run_cli(capsys, "run", *DAM[:4], "20", "--quiet", "--t-end", "0.004", "--output-every", "0.001",
                   "--out", old)[0] == 0
    assert len(_snapshots(old)) == 5
    keep = tmp_path / "old" / "notes.txt"
    keep.write_text("mine")
    rc, out, err = run_cli(capsys, "run", *DAM, "--t-end", "0.002", "--output-every", "0.001", "--out", old)
    assert rc == 2 and "--out" in err and "--overwrite" in err and "--resume" in err, err
    assert len(err.strip().splitlines()) == 1
    assert len(_snapshots(old)) == 5  # untouched
    rc, out, err = run_cli(capsys, "run", *DAM, "--t-end", "0.002", "--output-every", "0.001", "--out", old,
                           "--overwrite")
    assert rc == 0, err
    assert _snapshots(old) == ["snapshot_00000.h5", "snapshot_00001.h5", "snapshot_00002.h5"]
    xdmf = (tmp_path / "old" / "snapshots.xdmf").read_text()
    assert "snapshot_00002" in xdmf and "snapshot_00003" not in xdmf
    assert keep.read_text() == "mine"  # not a run file
    with pytest.raises(ws.ConfigError, match="already holds a run"):
        ws.Simulation(scenes.load("dam_break_2d", resolution=16), device="cpu", out_dir=old)


def test_second_run_into_a_locked_folder_is_refused(tmp_path, capsys):
    """A lock file with the pid of a live process refuses the run (naming folder and pid); one of a
    dead process (a killed run) is taken over; the lock is gone after the run."""
    out_dir = tmp_path / "run"
    out_dir.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (out_dir / LOCK).write_text(f"{holder.pid} {os.uname().nodename}\n")
        rc, out, err = run_cli(capsys, "run", *DAM, "--t-end", "0.001", "--out", str(out_dir))
        assert rc == 2 and str(holder.pid) in err and str(out_dir) in err, err
        assert not _snapshots(out_dir)
    finally:
        holder.kill()
        holder.wait()
    rc, out, err = run_cli(capsys, "run", *DAM, "--t-end", "0.001", "--out", str(out_dir))  # the holder is dead
    assert rc == 0, err
    assert not (out_dir / LOCK).exists()
    lock = RunLock(out_dir).acquire()  # this process: taken again, released once
    assert RunLock(out_dir).acquire().held
    lock.release()
    assert not (out_dir / LOCK).exists()


# ---------------------------------------------------------------------------------------------- restarts
def test_restart_of_no_slip_walls_is_bitwise_identical(tmp_path):
    """Snapshots do not hold the walls' mirror vectors (the no-slip ghost velocity); a restart used to run with
    zeros there.  They now come from the scene, by particle id."""
    def sim(out, restart=None):
        return ws.Simulation(scenes.load("poiseuille_2d", resolution=10), device="cpu", quiet=True,
                             out_dir=str(tmp_path / out), restart=restart)

    straight = sim("a")
    T = 10 * straight.model.cfl_acoustic * straight.pset.h / straight.model.c0
    straight.run(2 * T, output_every=T)
    first = sim("b")
    first.run(T, output_every=T)
    second = sim("b", restart=first.snapshot_files[-1])
    second.run(2 * T, output_every=T)
    _assert_same_series(str(tmp_path / "a"), str(tmp_path / "b"))


def test_restart_refuses_scene_parameters_and_appends_the_summary(tmp_path, capsys):
    """--set tank_length on a restart was ignored by the physics but recorded; the summary
    of a restart replaced the run's; a restart at t_end wrote a duplicate snapshot."""
    d = str(tmp_path / "r")
    common = [*DAM, "--output-every", "0.001", "--out", d]
    assert run_cli(capsys, "run", *common, "--t-end", "0.002")[0] == 0
    snap1 = os.path.join(d, "snapshot_00001.h5")
    snap2 = os.path.join(d, "snapshot_00002.h5")
    rc, out, err = run_cli(capsys, "run", *common, "--t-end", "0.003", "--restart", snap2, "--set", "tank_length=4")
    assert rc == 2 and "tank_length" in err, err
    rc, out, err = run_cli(capsys, "run", *common, "--t-end", "0.003", "--restart", snap1)  # snapshot 2 is later
    assert rc == 2 and "snapshot_00002.h5" in err and "--overwrite" in err, err
    rc, out, err = run_cli(capsys, "run", *common, "--t-end", "0.002", "--restart", snap2)
    assert rc == 2 and "--t-end" in err, err
    assert _snapshots(d) == ["snapshot_00000.h5", "snapshot_00001.h5", "snapshot_00002.h5"]
    assert run_cli(capsys, "run", *common, "--t-end", "0.003", "--restart", snap2)[0] == 0
    s = json.loads(open(os.path.join(d, "summary.json")).read())
    assert s["snapshots"] == ["snapshot_00000.h5", "snapshot_00001.h5", "snapshot_00002.h5", "snapshot_00003.h5"]
    assert [m["time"] for m in s["metrics"]] == pytest.approx([0.0, 0.001, 0.002, 0.003])
    assert len(s["pieces"]) == 2 and s["pieces"][1]["from"] == "snapshot_00002.h5"
