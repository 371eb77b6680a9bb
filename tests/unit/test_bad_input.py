"""Bad input, round two: each is one line naming the parameter (exit 2), never a traceback or a run that cannot
end: an end time or step size past the step limit, a resumed run's --t-end before its time, a lambda_splash above
1, a negative column, coincident particles placed one by one; SIGTERM during post says what is left."""
import os
import subprocess
import sys

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import cli, scenes

DAM = ["dam_break_2d", "--device", "cpu", "--resolution", "10"]


def run_cli(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line(err):
    return len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("extra,needle", [(["--t-end", "1e308"], "--t-end"),
                                          (["--t-end", "0.01", "--set", "dt=1e-30"], "dt")])
def test_step_counts_past_the_limit_are_refused(tmp_path, capsys, monkeypatch, extra, needle):
    def ran(*a, **k):
        raise AssertionError("the run started")

    monkeypatch.setattr(ws.Simulation, "run", ran)  # (it would take ~1e28 steps)
    rc, out, err = run_cli(capsys, "run", *DAM, *extra, "--out", str(tmp_path))
    assert rc == 2 and _one_line(err) and "the limit is 1,000,000,000 steps" in err and needle in err, err
    assert not [f for f in os.listdir(tmp_path) if f.startswith("snapshot_")]


def test_resume_with_t_end_before_the_run_time(tmp_path, capsys):
    assert run_cli(capsys, "run", *DAM, "--quiet", "--t-end", "0.004", "--output-every", "0.002", "--out",
                   str(tmp_path))[0] == 0
    before = (tmp_path / "summary.json").read_bytes()
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--out", str(tmp_path), "--resume",
                           "--t-end", "0.002")
    assert rc == 2 and _one_line(err) and "--t-end 0.002 s is before" in err and "t=0.004" in err, (out, err)
    assert "finished" not in out + err and (tmp_path / "summary.json").read_bytes() == before


def test_lambda_splash_above_one_is_refused():
    with pytest.raises(ws.ConfigError, match=r"lambda_splash must be in \[0, 1\]"):
        ws.Model(lambda_splash=1.2)
    assert ws.Model(lambda_splash=1.0).lambda_splash == 1.0


def test_negative_column_names_the_parameter(tmp_path, capsys):
    rc, out, err = run_cli(capsys, "run", "dam_break_3d", "--device", "cpu", "--set", "column=0.4,0.6,-0.6", "--out",
                           str(tmp_path))
    assert rc == 2 and _one_line(err) and "column must be 3 positive lengths" in err, err
    assert "math domain error" not in err


def _tank():
    s = ws.Scene(dim=2, dx=0.02, gravity=(0, -9.81, 0), model=ws.Model(c0=20.0))
    s.add_fluid_box((0, 0), (0.6, 0.3))
    s.add_wall_box((0, 0), (1.2, 0.6))
    return s


def test_coincident_particles_are_refused_naming_them():
    site = _tank().build().x[0, :2]  # a lattice site of the fluid box
    s = _tank()
    s.add_fluid_particles(np.array([[0.7, 0.1], site]))
    with pytest.raises(ws.ConfigError, match=r"add_fluid_particles particle 1 at \[0.01, 0.01\] coincides"):
        s.build()
    s = _tank()
    s.add_wall_particles(np.array([[0.9, 0.45], [0.9, 0.45]]))
    with pytest.raises(ws.ConfigError, match="add_wall_particles particle 0 at .* coincides"):
        s.build()
    s = _tank()
    s.add_fluid_particles(np.array([[0.7, 0.1], [0.72, 0.1]]))  # apart: accepted
    assert s.build().n_fluid == _tank().build().n_fluid + 2


def test_sigterm_during_post_says_what_is_left(tmp_path):
    code = ("import os, signal, sys\n"
            "import warp_sph.render.post_run as post\n"
            "from warp_sph import cli\n"
            "post.post_run = lambda *a, **k: os.kill(os.getpid(), signal.SIGTERM)\n"
            f"sys.exit(cli.main(['post', {str(tmp_path)!r}, '--device', 'cpu', '--ftle', '0.01']))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 143, p.stderr
    assert "terminated (SIGTERM) during post" in p.stderr and "run the command again" in p.stderr, p.stderr


@pytest.mark.parametrize("res, frac", [("15", "0.933"), ("2.5", "0.640")])
def test_a_resolution_that_does_not_fit_the_geometry_says_what_it_builds(tmp_path, capsys, res, frac):
    """dam_break_2d's column is resolution/2 x resolution dx: an odd or fractional resolution leaves a part of a cell
    unfilled on a side, and the run says how much of the column it builds."""
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--resolution", res, "--t-end", "0.0005",
                           "--quiet", "--out", str(tmp_path / res))
    assert rc == 0, err
    assert _one_line(err), err
    assert err.startswith("warp-sph: warning: ") and f"fills {frac} of its volume" in err, err


def test_a_resolution_that_fits_builds_it_all_without_a_warning():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ps = scenes.load("dam_break_2d", resolution=16).build()
    a = 0.05715  # the column's width; height 2a
    assert ps.n_fluid * ps.dx**2 == pytest.approx(2 * a * a, rel=1e-9)


@pytest.mark.parametrize("argv, needle", [
    (["rayleigh_taylor_2d", "--set", "a0=3"], "a0"),
    (["bubble_rise_2d", "--set", "centre_height=0.5"], "centre_height"),
    (["bubble_rise_2d", "--set", "width=1.5"], "width"),
])
def test_scene_parameters_that_cut_the_geometry_are_refused(tmp_path, capsys, argv, needle):
    rc, out, err = run_cli(capsys, "run", *argv, "--device", "cpu", "--out", str(tmp_path / "o"))
    assert rc == 2 and _one_line(err) and needle in err, err


def test_a_start_far_above_the_sound_speed_is_refused_naming_c0_and_the_mach_number():
    s = ws.Scene(dim=2, dx=0.01, model=ws.Model(c0=20.0))
    s.add_fluid_box((0.0, 0.0), (0.2, 0.2), velocity=(100.0, 0.0))
    s.add_wall_box((-0.05, -0.05), (0.5, 0.5))
    with pytest.raises(ws.ConfigError, match=r"100 m/s of phase 0 is Mach 5 against its c0 = 20 m/s"):
        ws.Simulation(s, device="cpu", quiet=True)
    s2 = ws.Scene(dim=2, dx=0.01, model=ws.Model(c0=20.0))  # Mach 0.1: runs
    s2.add_fluid_box((0.0, 0.0), (0.2, 0.2), velocity=(2.0, 0.0))
    s2.add_wall_box((-0.05, -0.05), (0.5, 0.5))
    ws.Simulation(s2, device="cpu", quiet=True).advance(1)
