"""One owner per output folder: a lock that the kernel frees when its owner dies, naming the owner.

``FolderLock(folder, name)`` opens ``folder/name`` and takes an exclusive ``flock`` on it. The
kernel releases that lock when the owning process ends in any way (exit, exception, SIGKILL), so a
lock left by a crashed run never blocks the next one, and no run can free another run's lock. The
file records ``{"pid", "started", "host"}`` (``started``: the process start time in clock ticks since
boot, from ``/proc``) so a refusal can say which process holds the folder. A lock file that exists
but is not locked is stale and is taken over.

Processes forked by the owner share its lock until they exit (the lock belongs to the open file).
"""

from __future__ import annotations

import atexit
import fcntl
import json
import os
import socket
from pathlib import Path

from viscogym.utils import files


class LockHeld(RuntimeError):
    """Another live process owns the folder."""


def process_start_time(pid: int) -> int | None:
    """Start time of process ``pid`` in clock ticks since boot, or None where ``/proc`` cannot tell."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    # the command name (field 2) may hold spaces and parentheses: split after the last ')'
    return int(stat[stat.rindex(")") + 2:].split()[19])  # field 22 of the line


def identity() -> dict:
    """This process as a lock records it."""
    return {"pid": os.getpid(), "started": process_start_time(os.getpid()), "host": socket.gethostname()}


class FolderLock:
    """Exclusive lock on ``folder``, held by this process until ``release()`` or its end."""

    def __init__(self, folder: Path | str, name: str = ".lock", what: str = "running"):
        self.path = Path(folder) / name
        self.what = what
        self._fd: int | None = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def owner(self) -> dict:
        """What the lock file says of its owner ({} if empty, unreadable or not a regular file)."""
        try:
            fd = files.open_own(self.path, os.O_RDONLY, "lock")
            try:
                data = os.read(fd, 4096)
            finally:
                os.close(fd)
            owner = json.loads(data.decode("utf-8") or "{}")
        except (OSError, ValueError):
            return {}
        return owner if isinstance(owner, dict) else {}

    def acquire(self) -> "FolderLock":
        if self.held:
            return self
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = self._open()
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                owner = self.owner()
                raise LockHeld(f"{self.path.parent}: process {owner.get('pid', '?')} is {self.what} here "
                               f"(lock {self.path.name}); wait for it to finish or stop it") from None
            # the file may have been removed (and made anew) between open and flock: lock the live one
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(identity()).encode(), 0)
        self._fd = fd
        atexit.register(self.release)
        return self

    def _open(self) -> int:
        """The lock file, opened without following a symbolic link and refused unless it is a regular
        file (a link in a folder a user received must not make the lock overwrite its target)."""
        return files.open_own(self.path, os.O_CREAT | os.O_RDWR, "lock")

    def release(self) -> None:
        """Remove the lock file and free the lock (only ever this process's own)."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)  # while still locked, so no other taker holds this inode
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> "FolderLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
