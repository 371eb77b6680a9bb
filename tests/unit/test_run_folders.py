"""Run folders, round two: --overwrite deletes only the files warp-sph wrote; a restart writes into its snapshot's
own folder (nothing written after the snapshot) or a folder holding no run; --resume refuses a folder whose files
are all unreadable and skips a corrupt last snapshot, saying so; the lock holds when runs start together; every
output file is written whole or not at all, a failed write named in one line; temporaries of killed writes go."""
import errno
import json
import multiprocessing
import os
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

import warp_sph as ws
from warp_sph import cli
from warp_sph.io import atomic, hdf5, xdmf
from warp_sph.io.run_dir import LOCK, RunLock

DAM = ["dam_break_2d", "--device", "cpu", "--resolution", "10", "--quiet"]
SERIES = ["--output-every", "0.001"]


def run_cli(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _snapshots(d):
    return sorted(f for f in os.listdir(d) if f.startswith("snapshot_"))


def _run(capsys, out_dir, t_end="0.002", *extra):
    rc, out, err = run_cli(capsys, "run", *DAM, *SERIES, "--t-end", t_end, "--out", str(out_dir), *extra)
    assert rc == 0, err
    return out_dir


def _xdmf_files(d):
    text = open(os.path.join(d, "snapshots.xdmf")).read()
    return sorted({w.split(":/")[0] for w in text.split(">") if ".h5:/" in w and w.startswith("snapshot_")})


def _one_line(err):
    return len(err.strip().splitlines()) == 1 and "Traceback" not in err


def _dead_pid():
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


# ---------------------------------------------------------------------------------------------- --overwrite
def test_overwrite_keeps_folders_it_did_not_write(tmp_path, capsys):
    """A user's render/ (or usd/) shares a name with warp-sph's: a folder holding no run is no run to replace,
    and a run's replacement deletes only warp-sph's own files in those folders."""
    (tmp_path / "render").mkdir()
    (tmp_path / "render" / "notes.txt").write_text("mine")
    (tmp_path / "usd").mkdir()
    (tmp_path / "usd" / "scene.usda").write_text("#usda 1.0")
    _run(capsys, tmp_path, "0.001", "--overwrite")
    assert (tmp_path / "render" / "notes.txt").read_text() == "mine"
    assert (tmp_path / "usd" / "scene.usda").read_text() == "#usda 1.0"
    (tmp_path / "render" / "slice").mkdir()
    for f in ("slice/slice_speed_00001.png", "slice/slice_vorticity_00001.png"):
        (tmp_path / "render" / f).write_bytes(b"png")
    (tmp_path / "usd" / "frames").mkdir()
    (tmp_path / "usd" / "frames" / "frame_00001.usdc").write_bytes(b"usd")
    (tmp_path / "usd" / "run.usdc").write_bytes(b"usd")
    _run(capsys, tmp_path, "0.001", "--overwrite")
    assert sorted(os.listdir(tmp_path / "render")) == ["notes.txt"]  # the frames deleted, the emptied folder too
    assert sorted(os.listdir(tmp_path / "usd")) == ["scene.usda"]
    assert _snapshots(tmp_path) == ["snapshot_00000.h5", "snapshot_00001.h5"]


@pytest.mark.parametrize("bad, needle", [(["--set", "nonsense=3"], "nonsense"), (["--set", "C_S=-1"], "C_S"),
                                         (["--set", "a=-2"], "a=-2"), (["--perf", "foo=1"], "foo"),
                                         (["--output-every", "-1"], "--output-every"),
                                         (["--resolution", "0"], "--resolution")])
def test_overwrite_with_a_bad_option_deletes_nothing(tmp_path, capsys, bad, needle):
    """--overwrite replaces a run only with one that can start: an option refused deletes nothing first."""
    _run(capsys, tmp_path)
    before = sorted(os.listdir(tmp_path))
    rc, _, err = run_cli(capsys, "run", *DAM, *SERIES, "--t-end", "0.002", "--out", str(tmp_path), "--overwrite", *bad)
    assert rc == 2 and needle in err and _one_line(err), err
    assert sorted(os.listdir(tmp_path)) == before


def test_render_folder_alone_is_no_run(tmp_path, capsys):
    (tmp_path / "render").mkdir()
    _run(capsys, tmp_path, "0.001")  # no --overwrite needed
    assert (tmp_path / "render").is_dir()


# ---------------------------------------------------------------------------------------------- restarts
def test_restart_into_a_folder_holding_another_run(tmp_path, capsys):
    ref, other = _run(capsys, tmp_path / "ref"), _run(capsys, tmp_path / "other", "0.004")
    before = {f: (other / f).read_bytes() for f in _snapshots(other)}
    argv = ["run", *DAM, *SERIES, "--t-end", "0.003", "--restart", str(ref / "snapshot_00001.h5"), "--out",
            str(other)]
    rc, out, err = run_cli(capsys, *argv)
    assert rc == 2 and "--out" in err and "already holds a run" in err and _one_line(err), err
    assert {f: (other / f).read_bytes() for f in _snapshots(other)} == before
    rc, out, err = run_cli(capsys, *argv, "--overwrite")
    assert rc == 0, err
    assert _snapshots(other) == ["snapshot_00002.h5", "snapshot_00003.h5"]  # numbering continues the snapshot's
    assert _xdmf_files(other) == ["snapshot_00002.h5", "snapshot_00003.h5"]
    assert json.loads((other / "summary.json").read_text())["snapshots"] == _snapshots(other)


def test_restart_from_a_middle_snapshot_into_its_own_folder(tmp_path, capsys):
    ref = _run(capsys, tmp_path / "ref", "0.004")
    argv = ["run", *DAM, *SERIES, "--t-end", "0.003", "--set", "mu=0.01", "--restart",
            str(ref / "snapshot_00002.h5"), "--out", str(ref)]
    before = {f: (ref / f).read_bytes() for f in _snapshots(ref)}
    rc, out, err = run_cli(capsys, *argv)
    assert rc == 2 and "snapshot_00003.h5, snapshot_00004.h5" in err and "--overwrite" in err and _one_line(err), err
    assert {f: (ref / f).read_bytes() for f in _snapshots(ref)} == before
    rc, out, err = run_cli(capsys, *argv, "--overwrite")
    assert rc == 0, err
    names = ["snapshot_00000.h5", "snapshot_00001.h5", "snapshot_00002.h5", "snapshot_00003.h5"]
    assert _snapshots(ref) == names and _xdmf_files(ref) == names  # one history
    s = json.loads((ref / "summary.json").read_text())
    assert s["snapshots"] == names and s["simulated_time"] == pytest.approx(0.003)
    assert ws.io.read_snapshot(str(ref / "snapshot_00003.h5"))["model"]["mu"] == 0.01
    for f in names[:3]:  # the earlier history is kept as it was
        assert (ref / f).read_bytes() == before[f]
    # from the last snapshot nothing is later: the restart appends without --overwrite
    rc, out, err = run_cli(capsys, "run", *DAM, *SERIES, "--t-end", "0.004", "--restart",
                           str(ref / "snapshot_00003.h5"), "--out", str(ref))
    assert rc == 0 and _snapshots(ref) == names + ["snapshot_00004.h5"], err


# ---------------------------------------------------------------------------------------------- unreadable files
def test_resume_with_only_empty_snapshots_is_refused(tmp_path, capsys):
    d = _run(capsys, tmp_path / "r")
    for f in _snapshots(d):
        open(d / f, "w").close()
    summary = (d / "summary.json").read_bytes()
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--out", str(d), "--resume")
    assert rc == 2 and _one_line(err), err
    assert "snapshot_00000.h5 (empty file)" in err and "snapshot_00002.h5 (empty file)" in err
    assert (d / "summary.json").read_bytes() == summary and _snapshots(d) == [f"snapshot_0000{k}.h5"
                                                                              for k in range(3)]


def _corrupt(path):
    """Random bytes over the stored positions of the snapshot (as a failing disk or a stray write would)."""
    with h5py.File(path, "r") as f:
        ds = f["x_full"].id
        offset = ds.get_offset() if ds.get_offset() is not None else ds.get_chunk_info(0).byte_offset
    with open(path, "r+b") as f:
        f.seek(offset + 8)
        f.write(np.random.default_rng(1).bytes(16))


def test_resume_skips_a_corrupt_or_truncated_last_snapshot_saying_so(tmp_path, capsys):
    d = _run(capsys, tmp_path / "r", "0.003")
    _corrupt(d / "snapshot_00003.h5")
    size = os.path.getsize(d / "snapshot_00002.h5")
    with open(d / "snapshot_00002.h5", "r+b") as f:
        f.truncate(size // 2)
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--quiet", "--out", str(d), "--resume")
    assert rc == 0, err
    assert "warning" in err and "snapshot_00003.h5" in err and "snapshot_00002.h5" in err
    assert "continuing from snapshot_00001.h5" in err and _one_line(err)
    for f in _snapshots(d):  # rewritten by the resumed run: every one readable again
        hdf5.read_restart(str(d / f))
    assert not (d / "last_good.h5").exists()


def test_restart_from_a_corrupt_snapshot_is_refused(tmp_path, capsys):
    d = _run(capsys, tmp_path / "r")
    _corrupt(d / "snapshot_00002.h5")
    rc, out, err = run_cli(capsys, "run", *DAM, "--t-end", "0.004", "--restart", str(d / "snapshot_00002.h5"),
                           "--out", str(tmp_path / "s"))
    assert rc == 2 and "snapshot_00002.h5" in err and _one_line(err), err
    assert not (tmp_path / "s").exists() or not _snapshots(tmp_path / "s")


def test_non_finite_or_escaped_values_are_refused_naming_the_dataset(tmp_path, capsys):
    d = _run(capsys, tmp_path / "r", "0.001")
    path = str(d / "snapshot_00001.h5")
    with h5py.File(path, "r+") as f:  # written through HDF5: the checksums hold, the values do not
        f["v"][0, 0] = np.nan
    rc, out, err = run_cli(capsys, "run", *DAM, "--t-end", "0.002", "--restart", path, "--out", str(tmp_path / "s"))
    assert rc == 2 and "snapshot_00001.h5" in err and "dataset v holds non-finite values" in err, err
    with h5py.File(path, "r+") as f:
        f["v"][0, 0] = 0.0
        f["x_full"][0, 1] = 50.0  # a fluid particle far above the domain
    with pytest.raises(ws.ConfigError, match="outside the domain along y"):
        hdf5.read_restart(path)


# ---------------------------------------------------------------------------------------------- the lock
def _contend(out_dir, barrier, results):
    barrier.wait()
    try:
        lock = RunLock(out_dir).acquire()
    except ws.ConfigError:
        results.put(0)
        return
    results.put(1)
    time.sleep(0.3)  # the others try while it is held
    lock.release()


@pytest.mark.parametrize("stale", [False, True])
def test_lock_is_held_by_one_of_several_processes_starting_together(tmp_path, stale):
    ctx = multiprocessing.get_context("fork")
    dead = _dead_pid()
    for round_ in range(8):
        out_dir = tmp_path / f"r{round_}"
        out_dir.mkdir()
        if stale:
            (out_dir / LOCK).write_text(f"{dead} {os.uname().nodename}\n")
        barrier, results = ctx.Barrier(4), ctx.Queue()
        procs = [ctx.Process(target=_contend, args=(str(out_dir), barrier, results)) for _ in range(4)]
        for p in procs:
            p.start()
        for p in procs:
            p.join(30)
        assert sum(results.get(timeout=5) for _ in procs) == 1, f"round {round_}"
        assert not (out_dir / LOCK).exists()


def test_unreadable_lock_of_a_holder_is_never_deleted(tmp_path):
    """A lock file held (flock) by a live process whose pid is not written yet: refused, and the file stays."""
    code = ("import fcntl, os, sys, time\n"
            f"fd = os.open({str(tmp_path / LOCK)!r}, os.O_CREAT | os.O_RDWR)\n"
            "fcntl.flock(fd, fcntl.LOCK_EX)\n"
            "print('held', flush=True)\n"
            "time.sleep(30)\n")
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(ws.ConfigError, match="in use by another run"):
            RunLock(tmp_path).acquire()
        assert (tmp_path / LOCK).exists()
    finally:
        holder.kill()
        holder.wait()
    lock = RunLock(tmp_path).acquire()  # its holder gone, the flock is free again
    lock.release()


# ---------------------------------------------------------------------------------------------- failed writes
@pytest.mark.parametrize("name", ["xdmf_connectivity.h5", "snapshots.xdmf"])
def test_disk_full_writing_the_xdmf_files_names_the_file(tmp_path, capsys, monkeypatch, name):
    real = atomic.write_atomic

    def full(path, data):
        if os.path.basename(str(path)) == name:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, data)

    monkeypatch.setattr(xdmf, "write_atomic", full)
    rc, out, err = run_cli(capsys, "run", *DAM, *SERIES, "--t-end", "0.001", "--out", str(tmp_path))
    assert rc == 1 and err.startswith(f"warp-sph: error: no space left writing {name}") and _one_line(err), err
    assert not (tmp_path / name).exists()  # nothing half-written
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_connectivity_is_built_in_memory(tmp_path, monkeypatch):
    """libhdf5 never writes xdmf_connectivity.h5 itself (on a full disk it crashed the process): the file comes
    whole from write_atomic."""
    written = {}
    monkeypatch.setattr(xdmf, "write_atomic", lambda path, data: written.setdefault(os.path.basename(path), data))
    xdmf.ensure_connectivity(str(tmp_path), 5)
    assert os.listdir(tmp_path) == [] and written["xdmf_connectivity.h5"][:8] == b"\x89HDF\r\n\x1a\n"


def test_folder_made_read_only_during_a_run(tmp_path, capsys, monkeypatch):
    """From the second snapshot on nothing can be created or deleted in the folder: the run's own error is reported
    in one line (not the lock's), exit 1."""
    out_dir = str(tmp_path / "r")
    state = {"ro": False}
    real_path, real_remove = atomic.atomic_path, os.remove

    def inside(p):
        return os.path.dirname(os.path.abspath(p)) == out_dir

    def atomic_path(path):
        if inside(path) and os.path.basename(path) == "snapshot_00001.h5":
            state["ro"] = True
        if state["ro"] and inside(path):
            raise PermissionError(errno.EACCES, "Permission denied", path)
        return real_path(path)

    def remove(p, *a, **k):
        if state["ro"] and inside(p):
            raise PermissionError(errno.EACCES, "Permission denied", p)
        return real_remove(p, *a, **k)

    monkeypatch.setattr(atomic, "atomic_path", atomic_path)
    monkeypatch.setattr(os, "remove", remove)
    rc, out, err = run_cli(capsys, "run", *DAM, *SERIES, "--t-end", "0.002", "--out", out_dir)
    assert rc == 1 and _one_line(err), err
    assert err.startswith("warp-sph: error: cannot write snapshot_00001.h5") and "Permission denied" in err, err


def test_temporaries_of_dead_writers_are_removed(tmp_path, capsys):
    d = _run(capsys, tmp_path / "r", "0.001")
    dead = d / f".snapshot_00002.h5.{_dead_pid()}.0123456789ab.tmp"
    live = d / f".snapshot_00003.h5.{os.getppid()}.0123456789ab.tmp"
    dead.write_bytes(b"half")
    live.write_bytes(b"being written")
    rc, out, err = run_cli(capsys, "run", "dam_break_2d", "--device", "cpu", "--quiet", "--out", str(d), "--resume",
                           "--t-end", "0.002")
    assert rc == 0, err
    assert not dead.exists() and live.exists()
    _run(capsys, d, "0.001", "--overwrite")
    assert not live.exists()  # --overwrite deletes every file of the run it replaces


def test_post_and_render_refuse_snapshots_of_another_scene(tmp_path, capsys):
    d = _run(capsys, tmp_path / "r", "0.001")
    other = tmp_path / "o"
    rc, out, err = run_cli(capsys, "run", "hydrostatic_2d", "--device", "cpu", "--resolution", "10", "--quiet",
                           "--t-end", "0.001", "--out", str(other))
    assert rc == 0, err
    os.replace(other / "snapshot_00001.h5", d / "snapshot_00005.h5")
    for cmd in (["post", str(d), "--device", "cpu"], ["render", str(d), "--device", "cpu", "--frames", "last"]):
        rc, out, err = run_cli(capsys, *cmd)
        assert rc == 2 and _one_line(err) and "snapshot_00005.h5 (scene 'hydrostatic_2d')" in err, (cmd, err)
