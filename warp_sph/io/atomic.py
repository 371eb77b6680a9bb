"""Atomic output: every file the solver writes (snapshots, JSON, XDMF, PNG) is built in memory, written to a temporary
name beside its target and renamed over it only when complete, so an interrupted run never leaves a corrupt file.
A write that fails (a full disk, a folder made read-only) is an OutputError of one line naming the file."""
from __future__ import annotations

import contextlib
import errno
import os
import re
import uuid

from warp_sph.errors import ConfigError, OutputError

# .NAME.PID.HEX.tmp: the temporary name of atomic_path (PID: the writing process)
TEMPORARY_RE = re.compile(r"\.(.+)\.(\d+)\.[0-9a-f]{12}\.tmp")


def ensure_dir(path, what):
    """Create folder `path` if needed; a ConfigError naming `what` (the user's parameter) where it cannot be created
    or written to."""
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"{what} {os.fspath(path)!r} cannot be created: {e.strerror or e}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConfigError(f"{what} {os.fspath(path)!r} is not writable")


def atomic_path(path):
    """A fresh temporary name next to `path` (same file system, so os.replace is atomic).  The file itself is created
    by the writer, so that it gets the usual permissions (umask) rather than mkstemp's 0600."""
    d = os.path.dirname(os.path.abspath(path)) or "."
    os.makedirs(d, exist_ok=True)
    return os.path.join(d, f".{os.path.basename(path)}.{os.getpid()}.{uuid.uuid4().hex[:12]}.tmp")


def output_error(e: OSError, path, nbytes=None) -> OutputError:
    """The OutputError of a failed write of `path`: one line naming the file and its folder."""
    if isinstance(e, OutputError):
        return e
    name, folder = os.path.basename(os.fspath(path)), os.path.dirname(os.path.abspath(path))
    if e.errno in (errno.ENOSPC, errno.EDQUOT):
        size = f" ({nbytes / 1e6:.3g} MB)" if nbytes else ""
        return OutputError(f"no space left writing {name}{size} in {folder}: free some space, then resume the run "
                           "(--resume)")
    return OutputError(f"cannot write {name} in {folder}: {e.strerror or e}")


def _remove_quietly(path):
    try:
        os.remove(path)
    except OSError:  # already gone, or the folder is read-only now: the write's own error is the one to report
        pass


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary path to write; on success it replaces `path`, on any failure it is removed."""
    tmp = atomic_path(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            _remove_quietly(tmp)
        raise


def write_atomic(path, data):
    """Write bytes or text to `path` atomically; an OSError is an OutputError naming the file."""
    try:
        with atomic_output(path) as tmp:
            with open(tmp, "xb" if isinstance(data, (bytes, bytearray)) else "x") as f:
                f.write(data)
    except OSError as e:
        raise output_error(e, path, len(data)) from None
    return path


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):  # none, or a number too large to be a pid
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def remove_stale_temporaries(folder) -> list:
    """Delete the temporaries (.NAME.PID.HEX.tmp) that dead processes left in `folder` (a write killed half-way);
    those of live processes stay.  The names removed."""
    gone = []
    try:
        names = os.listdir(folder)
    except OSError:
        return gone
    for f in names:
        m = TEMPORARY_RE.fullmatch(f)
        if m and int(m.group(2)) != os.getpid() and not _pid_alive(int(m.group(2))):
            _remove_quietly(os.path.join(folder, f))
            gone.append(f)
    return gone
