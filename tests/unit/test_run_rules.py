"""The rules of a run (warp_sph/run_rules.py), one place for the CLI and the Python API: the folder options, a resumed
run's arguments, model and output times, the end time, the step and output limits, each message in the caller's
option names; and a script gets them from Simulation as the command line does."""
import dataclasses
import warnings

import numpy as np
import pytest

import warp_sph as ws
from warp_sph import run_rules as rr
from warp_sph import scenes
from warp_sph.cli.common import CLI_NAMES
from warp_sph.snapshot import FIELDS, bytes_per_particle

START = rr.RunStart(time=0.0, dt_last_nonzero=0.0, resumed=False, restarted=False, recorded_every=None,
                    out_dir="runs/x", dt_estimate=(1e-4, "acoustic limit"), particles=1000, dim=2,
                    open_boundaries=False, writes_files=True)


def _resumed(time=0.5, every=0.1):
    return dataclasses.replace(START, time=time, dt_last_nonzero=1e-4, resumed=True, restarted=True,
                               recorded_every=every)


# ---------------------------------------------------------------------------------------------- the plan
def test_plan_of_a_new_run():
    p = rr.plan(1.0, 0.1, START)
    assert (p.t_end, p.every, p.finished, p.steps, p.outputs, p.warning) == (1.0, 0.1, False, 10_000, 11, None)
    assert rr.plan(1.0, None, START).every == 1.0  # one output at t_end


@pytest.mark.parametrize("names", [rr.API, CLI_NAMES])
def test_plan_refusals_name_the_option_as_the_caller_spells_it(names):
    with pytest.raises(ws.ConfigError, match=f"{names.output_every} must be a positive number"):
        rr.plan(1.0, 0.0, START, names)
    with pytest.raises(ws.ConfigError, match=f"{names.t_end} must be a number, got 'x'"):
        rr.plan("x", 0.1, START, names)
    with pytest.raises(ws.ConfigError, match=f"{names.t_end} must be a number greater than"):
        rr.plan(-1.0, 0.1, START, names)
    with pytest.raises(ws.ConfigError, match=f"the limit is 1,000,000,000 steps: choose a smaller {names.t_end}"):
        rr.plan(1e6, None, START, names)
    with pytest.raises(ws.ConfigError, match=f"the limit is 100,000 files: choose a larger {names.output_every}"):
        rr.plan(100.0, 1e-4, START, names)


def test_a_resumed_run_keeps_its_output_times_and_cannot_go_back():
    assert rr.plan(1.0, None, _resumed()).every == 0.1
    assert rr.plan(1.0, 0.1, _resumed()).every == 0.1
    with pytest.raises(ws.ConfigError, match="--output-every 0.05 s differs from the output interval of the run in "
                                             "runs/x, 0.1 s"):
        rr.plan(1.0, 0.05, _resumed(), CLI_NAMES)
    with pytest.raises(ws.ConfigError, match=r"t_end 0.2 s is before the time the run in runs/x has reached \(t=0.5"):
        rr.plan(0.2, None, _resumed())
    assert rr.plan(0.5, None, _resumed()).finished  # reached: nothing to do
    # a restart (not a resume) from its own time has nothing to run: refused
    with pytest.raises(ws.ConfigError, match="greater than the time the run starts from"):
        rr.plan(0.5, 0.1, dataclasses.replace(_resumed(), resumed=False))


def test_output_count_warning_and_size_from_the_field_table():
    p = rr.plan(1.0, 1e-3, START)  # 1,001 files
    per = START.particles * bytes_per_particle(2)
    assert p.outputs == 1001 and p.warning == (f"output_every 0.001 s writes 1,001 snapshot files of ~{per / 1e6:.3g} "
                                                f"MB ({1001 * per / 1e9:.3g} GB in all)")
    close = rr.plan(0.01, 5e-5, START, CLI_NAMES)  # outputs closer than the time step
    assert "--output-every 5e-05 s writes 201 snapshot files" in close.warning and "closer than the time step" in \
        close.warning
    # a run that writes no files (no out_dir) has no output limit; the step limit holds for every run
    assert rr.plan(100.0, 1e-4, dataclasses.replace(START, writes_files=False)).warning is None


def test_bytes_per_particle_is_what_the_table_writes():
    for dim in (2, 3):
        n = 7
        size = sum(np.zeros(f.dims(n, dim), f.dtype).nbytes for f in FIELDS if f.written_by == "run")
        assert bytes_per_particle(dim) * n == size
    assert bytes_per_particle(3, open_boundaries=True) == bytes_per_particle(3) + 4  # obid


# ---------------------------------------------------------------------------------------------- folder and resume
def test_folder_options():
    rr.check_folder_options("d", True, None, False)
    rr.check_folder_options(None, False, "s.h5", True)  # no resume: nothing to check here (io/run_dir.py's rules)
    for args, needle in (((None, True, None, False), "resume=True continues the run in out_dir: give out_dir"),
                         (("d", True, "s.h5", False), "it excludes restart="),
                         (("d", True, None, True), "resume=True and overwrite=True exclude each other")):
        with pytest.raises(ws.ConfigError, match=needle):
            rr.check_folder_options(*args)
    with pytest.raises(ws.ConfigError, match="--resume and --overwrite exclude each other"):
        rr.check_folder_options("d", True, None, True, CLI_NAMES)


def test_resumed_arguments_and_model():
    rec = {"scene": "s", "resolution": 16, "parameters": {"a": 1.0, "col": [0.4, 0.6]}, "model": {}}
    rr.check_same_arguments("w", rec, {"resolution": 16, "parameters": {"a": 1.0, "col": [0.4, 0.6]}})
    rr.check_same_arguments("w", rec, {"resolution": None, "parameters": {"col": (0.4, 0.6)}}, partial=True)
    with pytest.raises(ws.ConfigError, match="w: the run has resolution 16; --resolution 20 would change it"):
        rr.check_same_arguments("w", rec, {"resolution": 20, "parameters": {}}, CLI_NAMES, partial=True)
    with pytest.raises(ws.ConfigError, match="the run has scene parameter a=1.0; --set a=2 would change it"):
        rr.check_same_arguments("w", rec, {"resolution": None, "parameters": {"a": 2}}, CLI_NAMES, partial=True)
    with pytest.raises(ws.ConfigError, match="scene parameter col="):  # full: a parameter missing now is a change
        rr.check_same_arguments("w", rec, {"resolution": 16, "parameters": {"a": 1.0}})
    rr.check_same_model("w", {"C_S": 0.1, "mu": 1e-3}, {"C_S": 0.1}, partial=True)
    with pytest.raises(ws.ConfigError, match="Model field C_S=0.1; the scene's C_S=0.0 would change the model"):
        rr.check_same_model("w", {"C_S": 0.1}, {"C_S": 0.0})
    with pytest.raises(ws.ConfigError, match="w: the run is of scene 'a', not 'b'"):
        rr.check_same_scene_name("w", "a", "b")


# ---------------------------------------------------------------------------------------------- through the API
def _scene():
    return scenes.load("dam_break_2d", resolution=10)


def test_the_api_gets_the_rules_the_cli_enforces(tmp_path):
    out = str(tmp_path / "run")
    sim = ws.Simulation(_scene(), device="cpu", quiet=True, out_dir=out)
    with pytest.raises(ws.ConfigError, match="the limit is 1,000,000,000 steps: choose a smaller t_end"):
        sim.run(1e9, output_every=1e8)
    with pytest.raises(ws.ConfigError, match="the limit is 100,000 files: choose a larger output_every"):
        sim.run(0.1, output_every=1e-7)
    assert sim.step_count == 0  # refused before the first step
    loud = ws.Simulation(_scene(), device="cpu", quiet=False, out_dir=str(tmp_path / "loud"))
    with pytest.warns(UserWarning, match="output_every 5e-05 s writes .* closer than the time step"):
        loud.run(2e-4, output_every=5e-5)
    loud.close()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # quiet: no warning
        sim.run(2e-4, output_every=5e-5)
    sim.close()
    with pytest.raises(ws.ConfigError, match="resume=True and overwrite=True exclude each other"):
        ws.Simulation(_scene(), device="cpu", quiet=True, out_dir=out, resume=True, overwrite=True)
    resumed = ws.Simulation(_scene(), device="cpu", quiet=True, out_dir=out, resume=True)
    with pytest.raises(ws.ConfigError, match="t_end 0.0001 s is before the time the run in .* has reached"):
        resumed.run(1e-4)
    assert resumed.plan(2e-4).finished
    resumed.close()
