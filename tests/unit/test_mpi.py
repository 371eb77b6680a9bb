"""MPI domain decomposition: `mpiexec -n N warp-sph run SCENE --device cpu` against one process.

The decomposed run must give the particle fields of the serial run up to float32 round-off, compared by particle id
after ~100 steps.  Round-off is amplified by the flow: the yardstick is the serial run itself with its particle
arrays randomly permuted (another summation order, the same physics), measured 2026-12-14 on the CPU:
    2D dam break, resolution 40, 100 steps:        max|dx| 6.5e-5 dx, max |drho|/rho 1.8e-7
    3D dam break (narrow tank), resolution 10:      max|dx| 1.0e-3 dx, max |drho|/rho 2.5e-6
and the tolerances below sit a factor ~3-5 above those (the MPI runs measured 1.2e-5 / 4.3e-5 dx on 2 / 4 ranks in
2D, 4.6e-4 / 1.0e-3 dx in 3D).  A ghost layer one support radius wide (too thin: the passes of one stage chain four
neighbour searches) must fail the same comparison.  The runs are launched through subprocesses; skipped without
mpi4py or mpiexec."""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from warp_sph import Kind
from warp_sph.io.hdf5 import read_snapshot

try:
    import mpi4py  # noqa: F401
    HAVE_MPI4PY = True
except ImportError:
    HAVE_MPI4PY = False


def _mpiexec():
    here = os.path.join(os.path.dirname(sys.executable), "mpiexec")  # the mpich wheel's, beside the interpreter
    return here if os.path.exists(here) else shutil.which("mpiexec")


MPIEXEC = _mpiexec()
needs_mpi = pytest.mark.skipif(not HAVE_MPI4PY or MPIEXEC is None,
                               reason="needs mpi4py and mpiexec (pip install \"warp-sph[mpi]\")")

# ~100 steps of each case (the serial run's step count is checked)
CASES = {
    "2d": dict(scene="dam_break_2d", resolution=40, t_end=0.0372, sets=[], tol_dx=2e-4, tol_rho=1e-5),
    # surface_band="lambda": the detected band (the default) makes a particle's pressure form depend on its
    # neighbours' free-surface classes, so a round-off flip of one class (the ranks sum in another order) reaches
    # ~100 particles: measured 3.3e-5 (one particle, the final classes identical) against 2.0e-6 with the lambda
    # band.  The decomposition is checked with the band that depends on the particle alone.
    "3d": dict(scene="dam_break_3d", resolution=10, t_end=0.175,
               # h = 1.5 dx (the paper's 3D kernel): four slabs of this thin tank are each one support radius wide
               sets=["column=0.4,0.15,0.3", "tank=0.8,0.15,0.4", "surface_band=lambda", "h_factor=1.5"], tol_dx=5e-3,
               tol_rho=1e-5),
}


def _run(n_ranks, case, out, timeout=300):
    c = CASES[case]
    cmd = [sys.executable, "-m", "warp_sph.cli", "run", c["scene"], "--resolution", str(c["resolution"]),
           "--t-end", str(c["t_end"]), "--output-every", str(c["t_end"]), "--out", str(out), "--device", "cpu",
           "--quiet"]
    for s in c["sets"]:
        cmd += ["--set", s]
    if n_ranks > 1:
        cmd = [MPIEXEC, "-n", str(n_ranks)] + cmd
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def _final(out):
    return read_snapshot(os.path.join(str(out), "snapshot_00001.h5"))


def _differences(a, b):
    """(max |dx| / dx, max |drho| / rho) over the fluid, matched by id; the sets of ids must agree."""
    assert np.array_equal(a["id"], b["id"]), "the decomposed run lost or duplicated particles"
    f = a["kind"] == Kind.FLUID
    dx = float(a["dx"])
    ddx = float(np.max(np.abs(a["x"][f] - b["x"][f]))) / dx
    drho = float(np.max(np.abs(a["rho"][f] - b["rho"][f]) / a["rho"][f]))
    return ddx, drho


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    runs = {}
    for case in CASES:
        out = tmp_path_factory.mktemp(f"serial_{case}")
        r = _run(1, case, out)
        assert r.returncode == 0, r.stderr
        runs[case] = _final(out)
        # the tolerances were measured over ~75-110 steps (the step count depends on the model defaults)
        assert 60 <= int(runs[case]["step"]) <= 130, runs[case]["step"]
    return runs


@needs_mpi
@pytest.mark.parametrize("case,n_ranks", [("2d", 2), ("2d", 4), ("3d", 2), ("3d", 4)])
def test_decomposed_run_matches_one_rank(serial, tmp_path, case, n_ranks):
    r = _run(n_ranks, case, tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    a, b = serial[case], _final(tmp_path)
    assert int(b["step"]) == int(a["step"]) and abs(float(b["time"]) - float(a["time"])) < 1e-9
    ddx, drho = _differences(a, b)
    c = CASES[case]
    print(f"{case} {n_ranks} ranks: max|dx| {ddx:.3g} dx, max|drho|/rho {drho:.3g}")
    assert ddx < c["tol_dx"] and drho < c["tol_rho"], (ddx, drho)
    # mass and particle count conserved across the migrations
    f = a["kind"] == Kind.FLUID
    assert np.count_nonzero(b["kind"] == Kind.FLUID) == np.count_nonzero(f)
    assert np.sum(b["mass"][f], dtype=np.float64) == pytest.approx(np.sum(a["mass"][f], dtype=np.float64), rel=1e-12)
    s = json.load(open(tmp_path / "summary.json"))
    m = s["mpi"]
    assert m["ranks"] == n_ranks and m["fluid_particles"] == int(np.count_nonzero(f))
    assert m["fluid_mass"] == pytest.approx(float(np.sum(a["mass"][f], dtype=np.float64)), rel=1e-12)
    assert sum(p["owned"] for p in m["per_rank"]) == int(np.count_nonzero(f))
    assert max(p["owned"] for p in m["per_rank"]) <= 1.2 * np.count_nonzero(f) / n_ranks + 20  # load balance


THIN_HALO = """
import sys
import warp_sph as ws
from warp_sph import scenes
from warp_sph import Kind
from warp_sph.parallel.driver import DistributedSimulation
scene = scenes.load("dam_break_2d", resolution=40)
R = 2.0 * scene.smoothing_length()
sim = DistributedSimulation(scene, device="cpu", out_dir=sys.argv[1], quiet=True, halo_width=R)
sim.run({t_end}, output_every={t_end})
"""


@needs_mpi
def test_too_thin_ghost_layer_is_detected(serial, tmp_path):
    """The comparison can fail: a ghost layer of one support radius misses the chained passes' reach."""
    code = THIN_HALO.format(t_end=CASES["2d"]["t_end"])
    r = subprocess.run([MPIEXEC, "-n", "2", sys.executable, "-c", code, str(tmp_path)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    ddx, drho = _differences(serial["2d"], _final(tmp_path))
    print(f"ghost layer R: max|dx| {ddx:.3g} dx, max|drho|/rho {drho:.3g}")
    assert ddx > 10 * CASES["2d"]["tol_dx"] or drho > 10 * CASES["2d"]["tol_rho"], (ddx, drho)


@needs_mpi
def test_blow_up_under_mpi_stops_with_a_message_and_keeps_the_last_snapshot(tmp_path):
    # a fixed dt far above the acoustic limit (2.5 h/c0 is caught at step 1 on one process, tests/stability)
    cmd = [MPIEXEC, "-n", "2", sys.executable, "-m", "warp_sph.cli", "run", "dam_break_2d", "--resolution", "20",
           "--t-end", "0.05", "--output-every", "0.05", "--out", str(tmp_path), "--device", "cpu", "--quiet",
           "--set", "dt=0.004", "--set", "dt_unsafe=true"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 3, r.stdout + r.stderr
    assert "blew up" in r.stderr and "MPI ranks" in r.stderr, r.stderr
    assert "last good state written to" in r.stderr, r.stderr
    last = read_snapshot(os.path.join(str(tmp_path), "last_good.h5"))
    assert np.all(np.isfinite(last["x"])) and last["time"] == 0.0


@needs_mpi
def test_too_many_ranks_is_a_config_error(tmp_path):
    """2 slabs of a 6-particle-high column are thinner than R = 4 dx: a clear error naming the rank count."""
    cmd = [MPIEXEC, "-n", "2", sys.executable, "-m", "warp_sph.cli", "run", "dam_break_2d", "--resolution", "6",
           "--t-end", "0.001", "--out", str(tmp_path), "--device", "cpu", "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert "ranks: 2 MPI ranks" in r.stderr and "use at most 1 ranks" in r.stderr, r.stderr[-2000:]
    assert "Traceback" not in r.stderr


def test_serial_run_needs_no_mpi4py():
    """warp_sph imports and runs without mpi4py; the MPI path then names the extra to install."""
    code = ("import sys; sys.modules['mpi4py'] = None\n"
            "import warp_sph, warp_sph.cli, warp_sph.parallel\n"
            "from warp_sph.parallel import comm\n"
            "assert comm.world_size_from_env() == 1\n"
            "try:\n    comm.world()\nexcept warp_sph.ConfigError as e:\n    print('ERR', e)\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE")}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr
    assert "ERR an MPI run needs mpi4py" in r.stdout and 'warp-sph[mpi]' in r.stdout


def test_balanced_slabs_at_count_quantiles():
    """Slab boundaries at the particle-count quantiles: a fluid twice as dense on the left gets thinner slabs there."""
    from warp_sph.parallel.decomposition import balanced_slabs, local_histogram

    dx = 0.01
    x = np.concatenate([np.arange(0.0, 0.5, dx / 2), np.arange(0.5, 1.0, dx)])  # 100 + 50 layers
    edges = np.linspace(-0.1, 1.1, 241)  # bins dx/2
    slabs = balanced_slabs(local_histogram(x, edges), edges, 3, axis=0, R=2 * dx, dx=dx)
    counts = np.bincount(slabs.owner(x), minlength=3)
    assert np.all(np.abs(counts - len(x) / 3) <= 2), counts
    assert slabs.bounds[0] == pytest.approx(0.25, abs=dx) and slabs.bounds[1] == pytest.approx(0.5, abs=dx)
    from warp_sph import ConfigError
    with pytest.raises(ConfigError, match="ranks: 60 MPI ranks"):
        balanced_slabs(local_histogram(x, edges), edges, 60, axis=0, R=2 * dx, dx=dx)


def test_halo_width_counts_the_chained_passes():
    """walls -> gradients -> vicinity -> rhs: four support radii with walls, PST and free surface; one fewer without
    the free-surface vicinity (no PST) or without walls; plus twice the displacement bound of one step."""
    import dataclasses

    from warp_sph import scenes
    from warp_sph.parallel.decomposition import chained_neighbour_passes, halo_width
    from warp_sph.solver import pass_config

    ps = scenes.load("dam_break_2d", resolution=10).build()
    cfg = pass_config(ps)
    assert chained_neighbour_passes(cfg, has_walls=True) == 4
    assert chained_neighbour_passes(cfg, has_walls=False) == 3
    assert chained_neighbour_passes(dataclasses.replace(cfg, pst=False), has_walls=True) == 3
    R = 2 * ps.h
    assert halo_width(cfg, ps, True) == pytest.approx(4 * R + 2 * ps.model.cfl_acoustic * ps.h)
