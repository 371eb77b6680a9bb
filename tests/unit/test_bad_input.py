"""Bad input, round two: each is one line naming the parameter (exit 2), never a traceback or a run that cannot
end: an end time or step size past the step limit, a resumed run's --t-end before its time, a lambda_splash above
1, a negative column, coincident particles placed one by one; SIGTERM during post says what is left."""
import os
import subprocess
import sys

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import cli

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
            "import warp_sph.render.post as post\n"
            "from warp_sph import cli\n"
            "post.post_run = lambda *a, **k: os.kill(os.getpid(), signal.SIGTERM)\n"
            f"sys.exit(cli.main(['post', {str(tmp_path)!r}, '--device', 'cpu', '--ftle', '0.01']))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 143, p.stderr
    assert "terminated (SIGTERM) during post" in p.stderr and "run the command again" in p.stderr, p.stderr
