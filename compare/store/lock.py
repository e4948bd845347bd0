"""One writer at a time: the store's flock on `store.lock`, with its holder in the file."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import socket
import time
from pathlib import Path

from firetruck_core.files import WriteError, make_dir, now
from firetruck_core.files import _FILE_MODE

from .errors import StoreError, StoreLocked, StoreWriteError

LOCK = "store.lock"


def make_store_dir(directory: Path) -> None:
    """Create a store's directory: StoreError (naming it; exit 2) where a path is in the way
    (a file, a symbolic link in a loop or to nothing), StoreWriteError (exit 3, as for an
    existing store) where the disk refuses (read-only, no permission, full)."""
    try:
        make_dir(directory)
    except WriteError as exc:
        message = str(exc).replace("the directory", "the store")
        if getattr(exc, "errno", None) in (errno.ENOTDIR, errno.EEXIST, errno.ELOOP):
            raise StoreError(message) from None
        raise StoreWriteError(message) from None


LOCK_TRIES, LOCK_RETRY_S = 10, 0.05  # a reader's brief shared lock is not a writer


class Lock:
    """The writer's hold on a store: `flock` on `store.lock`, holder info in the file.

    `stale`: the holder info a previous writer left behind without releasing the lock (it
    died: the kernel released it). `problem`: why no OS lock could be taken (a file system
    without flock); the writer then goes on unlocked and says so.
    """

    def __init__(self, path: Path, fd: int, stale: dict | None, problem: str | None):
        self.path, self.fd, self.stale, self.problem = path, fd, stale, problem

    def record(self) -> dict:
        """For the session log."""
        return {"lock": "unavailable: " + self.problem if self.problem else "flock",
                **({"stale_lock": self.stale} if self.stale else {})}

    def release(self) -> None:
        if self.fd is None:
            return
        # Unlink while still holding it: a writer that opened the old file notices (inode).
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        os.close(self.fd)
        self.fd = None


def _holder_info(fd: int) -> dict | None:
    try:
        text = os.pread(fd, 4096, 0).decode("utf-8", errors="replace").strip()
        info = json.loads(text) if text else None
    except (OSError, ValueError):
        return {"host": "?", "pid": "?", "started": "?"} if text else None
    return info if isinstance(info, dict) else None


def describe_holder(info: dict | None) -> str:
    if not info:
        return "a process that left no holder information"
    return (f"host {info.get('host', '?')}, pid {info.get('pid', '?')}, "
            f"started {info.get('started', '?')}")


NO_FLOCK = (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL)


def acquire(directory: str | Path) -> Lock:
    """Take the store's writer lock (creating the directory); StoreLocked if it is held."""
    directory = Path(directory)
    make_store_dir(directory)
    path = directory / LOCK
    for attempt in range(LOCK_TRIES):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, _FILE_MODE)
        except OSError as exc:
            raise StoreWriteError(f"cannot write {path}: {exc.strerror}") from None
        problem = None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder_info(fd)
            os.close(fd)
            if attempt + 1 < LOCK_TRIES:
                time.sleep(LOCK_RETRY_S)
                continue
            raise StoreLocked(f"{directory} is being written by another sweep "
                              f"({describe_holder(holder)}); wait for it to end or stop it, "
                              "or use another --out") from None
        except OSError as exc:
            if exc.errno not in NO_FLOCK:
                os.close(fd)
                raise StoreWriteError(f"cannot lock {path}: {exc.strerror}") from None
            problem = f"flock on {path}: {exc.strerror}"
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if not same:  # its holder released and removed it after we opened it: again
            os.close(fd)
            continue
        stale = _holder_info(fd)
        info = json.dumps({"host": socket.gethostname(), "pid": os.getpid(), "started": now()})
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, (info + "\n").encode(), 0)
            os.fsync(fd)
        except OSError as exc:
            os.close(fd)
            raise StoreWriteError(f"cannot write {path}: {exc.strerror}") from None
        return Lock(path, fd, stale, problem)
    raise StoreLocked(f"{directory}: cannot take the lock {path} (it keeps being replaced)")


@contextlib.contextmanager
def locked(directory: str | Path):
    """The writer lock for the duration of a `with` block."""
    lock = acquire(directory)
    try:
        yield lock
    finally:
        lock.release()


def writer(directory: str | Path) -> dict | None:
    """The holder info of a sweep writing into the store now, or None (no writer, or unknown
    on a file system without flock). For readers: takes no lock for longer than a moment."""
    try:
        fd = os.open(Path(directory) / LOCK, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return _holder_info(fd) or {}
    except OSError:
        return None
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)
