"""Nothing lost, nothing mixed: bad input is a ConfigError naming it before anything is allocated or run,
a full disk and SIGTERM end a run with a message, Warp's CUDA-driver warning only shows where CUDA is asked for.
(The folder rules, the lock and the restart items are in test_resume.py.)"""
import errno
import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import cli, scenes
from warp_sph.io import hdf5

TINY = ["dam_break_2d", "--device", "cpu", "--resolution", "16", "--t-end", "0.002", "--output-every", "0.001"]


def run_cli(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _tank(dx=0.02):
    return ws.Scene(dim=2, dx=dx, gravity=(0, -9.81, 0), model=ws.Model(c0=20.0))


# ---------------------------------------------------------------------------------------------- geometry (3, 7)
def test_periodic_wall_box_longer_than_the_period():
    s = _tank()
    s.add_fluid_box((0, 0), (0.6, 0.3))
    s.add_wall_box((0, 0), (1.2, 0.6))
    s.set_periodic(x=True)
    with pytest.raises(ws.ConfigError, match=r"wall box \[0, 0\] to \[1.2, 0.6\] m is 1.2 m long along the periodic x"):
        s.build()


def test_fluid_overlapping_fluid_or_walls_is_refused():
    s = _tank()
    s.add_fluid_box((0, 0), (0.6, 0.3))
    s.add_fluid_box((0.5, 0), (0.8, 0.3))
    s.add_wall_box((0, 0), (1.2, 0.6))
    with pytest.raises(ws.ConfigError, match=r"fluid boxes \[0, 0\] to \[0.6, 0.3\] m and \[0.5, 0\] to \[0.8, 0.3\] m "
                                             r"overlap"):
        s.build()
    s = _tank()
    s.add_fluid_box((0, 0), (0.6, 0.3))
    s.add_wall_box((0.1, 0), (1.2, 0.6))  # the fluid reaches into the layers of the -x wall
    with pytest.raises(ws.ConfigError, match=r"overlaps the wall layers of wall box \[0.1, 0\] to \[1.2, 0.6\] m at "
                                             r"its -x face"):
        s.build()


def test_tank_shorter_than_the_column(tmp_path, capsys):
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--set", "tank_length=0.5", "--out",
                           str(tmp_path))
    assert rc == 2 and "wall layers" in err and "+x face" in err and len(err.strip().splitlines()) == 1, err


def test_fluid_outside_every_wall_box_is_a_warning_and_open_scenes_build():
    s = _tank()
    s.add_fluid_box((2, 0), (2.6, 0.3))
    s.add_wall_box((0, 0), (1.2, 0.6))
    with pytest.warns(UserWarning, match="outside every wall box"):
        s.build()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert scenes.load("davinci_jet", resolution=4).build().n_fluid > 0
        assert scenes.load("channel_2d", resolution=8).build().n_fluid > 0


# ---------------------------------------------------------------------------------------------- size (6)
def test_particle_count_is_checked_before_allocating():
    with pytest.raises(ws.ConfigError, match=r"needs 1e\+12 particles at dx=1e-06 m: about .*TiB of host memory"):
        ws.Scene(dim=2, dx=1e-6).add_fluid_box((0, 0), (1, 1))
    s = ws.Scene(dim=2, dx=0.01, max_particles=5000)  # the limit is overridable
    s.add_fluid_box((0, 0), (0.5, 0.5))  # 2,500
    with pytest.raises(ws.ConfigError, match=r"needs 1e\+04 particles.*Scene.max_particles"):
        s.add_fluid_box((0, 0.6), (1, 1.6))
    with pytest.raises(ws.ConfigError, match="max_particles"):
        ws.Scene(dim=2, dx=0.01, max_particles=0)


# ---------------------------------------------------------------------------------------------- c0 (8)
def test_c0_too_small_for_the_initial_pressure(tmp_path, capsys):
    rc, out, err = run_cli(capsys, "run", *TINY, "--set", "c0=0.5", "--out", str(tmp_path))
    assert rc == 2 and "Model.c0=0.5 m/s is too small" in err and len(err.strip().splitlines()) == 1, err
    need = float(err.split("c0 must be at least ")[1].split()[0])
    # the inverse Tait EOS at the column's bottom pressure rho g H (H = 2a): (1 + 7 p / (rho0 c^2))^(1/7) = 1.25
    p = 1000.0 * 9.81 * (2 * 0.05715 - 0.5 * 2 * 0.05715 / 16)  # the lowest particle row sits dx/2 above the floor
    assert need == pytest.approx((7 * p / (1000.0 * (1.25**7 - 1))) ** 0.5, rel=2e-3)
    scenes.load("dam_break_2d", resolution=16, model={"c0": need}).build()  # that c0 starts


# ---------------------------------------------------------------------------------------------- model (9, 14)
@pytest.mark.parametrize("kw,match", [
    ({"gamma": float("inf")}, "gamma"), ({"lambda_splash": 5.0}, "lambda_splash"),
    ({"lambda_splash": float("nan")}, "lambda_splash"), ({"rho_ratio_bounds": 0.5}, "rho_ratio_bounds"),
    ({"rho_ratio_bounds": (0.9, 1.1, 5.0)}, "rho_ratio_bounds"), ({"C_S": True}, "C_S"), ({"c0": "20"}, "c0"),
])
def test_model_values_are_checked(kw, match):
    with pytest.raises(ws.ConfigError, match=match):
        ws.Model(**kw)


@pytest.mark.parametrize("setting", ["rho_ratio_bounds=0.5", "rho_ratio_bounds=0.9,1.1,5", "gamma=inf",
                                     "lambda_splash=nan"])
def test_model_settings_on_the_command_line(tmp_path, capsys, setting):
    rc, out, err = run_cli(capsys, "run", *TINY, "--set", setting, "--out", str(tmp_path))
    assert rc == 2 and setting.split("=")[0] in err and "Traceback" not in err, err


def test_vector_scene_parameter_of_the_wrong_length(tmp_path, capsys):
    rc, out, err = run_cli(capsys, "run", "dam_break_3d", "--device", "cpu", "--set", "column=1,2", "--out",
                           str(tmp_path))
    assert rc == 2 and "column" in err and "3 comma-separated numbers" in err, err


def test_api_numbers_of_any_real_type_and_no_bools_or_strings(tmp_path):
    s = ws.Scene(dim=np.int64(2), dx=np.float32(0.05), gravity=(0, -9.81, 0), model=ws.Model(c0=np.float32(20.0)))
    assert s.dx == pytest.approx(0.05) and s.dim == 2 and s.model.c0 == 20.0 and type(s.model.c0) is float
    for kw, match in (({"dim": 2, "dx": True}, "dx"), ({"dim": 2.0, "dx": 0.05}, "dim"),
                      ({"dim": 2, "dx": 0.05, "gravity": "down"}, "gravity")):
        with pytest.raises(ws.ConfigError, match=match):
            ws.Scene(**kw)
    s.add_fluid_box((0, 0), (0.5, 0.25))
    s.add_wall_box((0, 0), (1, 0.5))
    sim = ws.Simulation(s, device="cpu", quiet=True)
    with pytest.raises(ws.ConfigError, match="output_every"):
        sim.run(0.01, output_every="0.005")
    with pytest.raises(ws.ConfigError, match="t_end"):
        sim.run(True)
    sim.run(np.float32(0.002), output_every=np.float64(0.001))
    assert sim.time == pytest.approx(0.002)


# ---------------------------------------------------------------------------------------------- disk full (5)
def test_disk_full_is_one_line_and_exit_1(tmp_path, capsys, monkeypatch):
    real = hdf5.write_atomic
    calls = []

    def full_on_second(path, data):  # the disk fills while the second snapshot is written
        if os.path.basename(str(path)).startswith("snapshot_"):
            calls.append(path)
            if len(calls) == 2:
                raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, data)

    monkeypatch.setattr(hdf5, "write_atomic", full_on_second)
    out_dir = tmp_path / "run"
    rc, out, err = run_cli(capsys, "run", *TINY, "--quiet", "--out", str(out_dir))
    assert rc == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warp-sph: error: no space left writing snapshot_00001.h5"), err
    assert sorted(f for f in os.listdir(out_dir) if f.endswith(".h5") and f.startswith("snap")) == \
        ["snapshot_00000.h5"]
    assert not [f for f in os.listdir(out_dir) if f.endswith(".tmp")]
    assert ws.io.read_snapshot(str(out_dir / "snapshot_00000.h5"))["time"] == 0.0  # intact
    assert json.loads((out_dir / "summary.json").read_text())["status"] == "failed"


# ---------------------------------------------------------------------------------------------- SIGTERM (12)
def test_sigterm_is_handled_like_ctrl_c(tmp_path):
    """A batch system's SIGTERM used to end the process at once (exit 143, no message, no summary)."""
    code = ("import os, signal, sys\n"
            "import warp_sph as ws\n"
            "from warp_sph import cli\n"
            "ws.Simulation.run = lambda self, *a, **k: os.kill(os.getpid(), signal.SIGTERM)\n"
            f"sys.exit(cli.main({['run', *TINY, '--out', str(tmp_path)]!r}))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 143, p.stderr
    assert "terminated (SIGTERM)" in p.stderr and "--resume" in p.stderr
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "interrupted"


# ---------------------------------------------------------------------------------------------- outputs (13)
def test_output_every_far_below_the_step(tmp_path, capsys):
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--output-every", "1e-7", "--t-end",
                           "0.01", "--out", str(tmp_path / "r"))
    assert rc == 2 and "100,001 snapshot files" in err and "--output-every" in err, err
    assert not (tmp_path / "r" / "snapshot_00000.h5").exists()
    rc, out, err = run_cli(capsys, "run", *TINY[:5], "--t-end", "0.0005", "--output-every", "0.0001", "--out",
                           str(tmp_path / "s"))
    assert rc == 0 and "warning: --output-every 0.0001 s writes 6 snapshot files" in err
    assert "closer than the time step" in err


# ---------------------------------------------------------------------------------------------- CUDA warning (15)
def test_no_cuda_driver_warning_when_cpu_is_asked_for(tmp_path):
    import warp as wp

    ws.device.init_warp()
    if wp.is_cuda_available():
        pytest.skip("a CUDA device is present")
    p = subprocess.run([sys.executable, "-m", "warp_sph.cli", "run", *TINY, "--quiet", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "CUDA driver" not in p.stderr and p.stderr == ""
    p = subprocess.run([sys.executable, "-m", "warp_sph.cli", "run", *TINY[:1], "--device", "cuda", "--out",
                        str(tmp_path / "c")], capture_output=True, text=True, timeout=300)
    assert p.returncode == 2 and "no CUDA device" in p.stderr
