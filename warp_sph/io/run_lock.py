"""The lock of a run folder: out_dir/.warp-sph.lock, holding "PID HOST" of the one process that writes there.

The lock is an flock(2) on that file, taken without waiting: the kernel grants it to one process only, also when
several start together, and gives it back when the process dies (a killed run leaves no lock to clean up).  The file
is never deleted by a process that does not hold the flock, and its content is only written under it; a file
naming another live process on this host (or a process on another host) is respected as well."""
from __future__ import annotations

import fcntl
import os
import socket

from warp_sph.errors import ConfigError

from .atomic import _pid_alive

LOCK = ".warp-sph.lock"


def _read_holder(path):
    """(pid, host) written in the lock file, or None where it holds none (empty, being written, or garbage)."""
    try:
        with open(path) as f:
            pid, host = f.read().split()[:2]
        return int(pid), host
    except (OSError, ValueError):
        return None


class RunLock:
    """out_dir/.warp-sph.lock: one process at a time writes to a run folder.

    acquire(): the flock of the lock file, then "PID HOST" written into it; a lock this process already holds is
    taken again (release() of that inner one leaves it); a lock held by another process is a ConfigError naming the
    folder and the holder's pid.  release() deletes the file and gives back the flock (never raises)."""

    def __init__(self, out_dir, what="out_dir"):
        self.out_dir = os.fspath(out_dir)
        self.path = os.path.join(self.out_dir, LOCK)
        self.what = what
        self.held = False
        self._fd = None

    def _busy(self, holder):
        who = f"pid {holder[0]} on {holder[1]}" if holder else "a process starting at the same moment"
        return ConfigError(f"{self.what} {self.out_dir!r} is in use by another run ({who}, lock file {self.path}); "
                           "wait for it to finish, or choose another folder")

    def _open_locked(self):
        """A descriptor holding the flock of the lock file as it now is (the file may be deleted and created anew
        by a releasing holder between open and flock: then open again); None where another process holds it."""
        for _ in range(10):
            fd = os.open(self.path, os.O_CREAT | os.O_RDWR, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                return None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                return fd
            os.close(fd)
        raise ConfigError(f"{self.what} {self.out_dir!r}: cannot take the lock file {self.path} (other runs keep "
                          "starting in the same folder)")

    def acquire(self):
        me = (os.getpid(), socket.gethostname())
        if _read_holder(self.path) == me:  # this process holds it (the CLI, then its Simulation)
            self.held = True
            return self
        fd = self._open_locked()
        if fd is None:
            raise self._busy(_read_holder(self.path))
        holder = _read_holder(self.path)  # written by a version without flock, or on another host
        if holder is not None and holder != me and (holder[1] != me[1] or _pid_alive(holder[0])):
            os.close(fd)
            raise self._busy(holder)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{me[0]} {me[1]}\n".encode(), 0)
        self._fd, self.held = fd, True
        return self

    def release(self):
        """Give the lock back: the file deleted (while the flock is still held), then the flock.  An error here (a
        folder made read-only) is not raised: the run's own outcome is the one to report."""
        if self._fd is not None:
            try:
                os.remove(self.path)
            except OSError:
                pass
            os.close(self._fd)
            self._fd = None
        self.held = False

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
