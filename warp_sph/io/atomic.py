"""Atomic output: every file the solver writes (snapshots, JSON, XDMF, PNG) goes to a temporary name beside its
target and is renamed over it only when complete, so an interrupted run never leaves a corrupt file."""
from __future__ import annotations

import contextlib
import os
import uuid

from warp_sph.errors import ConfigError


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


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary path to write; on success it replaces `path`, on any failure it is removed."""
    tmp = atomic_path(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def write_atomic(path, data):
    """Write bytes or text to `path` atomically."""
    with atomic_output(path) as tmp:
        with open(tmp, "xb" if isinstance(data, (bytes, bytearray)) else "x") as f:
            f.write(data)
    return path
