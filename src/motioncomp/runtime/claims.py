"""Claim an output path for one process: a second process writing the same output is refused at its start.

:func:`claim` creates ``.NAME.lock`` beside the output NAME in one atomic step (a hard link of a
lock file already filled in with the pid, host and start time, which fails when the name exists,
as ``O_CREAT|O_EXCL`` does) and holds an exclusive ``flock`` on it while the process runs. The
kernel drops that lock when the process dies however it dies, so a lock file that can be locked
is stale (its writer is gone, even if its pid was reused since) and is taken over. The claim is
released, and the lock file removed, when the ``with`` block ends.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import time
import uuid
from pathlib import Path
from typing import Iterator

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.faults import fault_point
from motioncomp.runtime.files import resolved


def lock_path(path: Path) -> Path:
    """The lock file that claims ``path``: ``.NAME.lock`` beside the resolved path (symlinks followed)."""
    path = resolved(path, "cannot claim")
    if not path.name:
        raise MotioncompError(f"cannot claim {path}: it has no name")
    return path.parent / f".{path.name}.lock"


def _owner(lock: Path) -> str:
    """Who holds ``lock``, for the error message: 'process PID (started HH:MM:SS)' and the host if not ours."""
    try:
        info = json.loads(lock.read_text())
        started = time.strftime("%H:%M:%S", time.localtime(float(info["started"])))
        where = "" if info.get("host") == socket.gethostname() else f" on {info.get('host')}"
        return f"process {int(info['pid'])}{where} (started {started})"
    except (OSError, ValueError, KeyError, TypeError):
        return f"another process (lock file {lock})"


def _created_parents(path: Path) -> list[Path]:
    """Create ``path``'s missing parent directories; the ones created, deepest first."""
    missing = [p for p in path.parents if not p.exists()]
    path.parent.mkdir(parents=True, exist_ok=True)
    return missing


def _publish(lock: Path) -> int | None:
    """Create ``lock`` whole and locked; its descriptor, or None when the name is taken."""
    tmp = lock.with_name(f"{lock.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_RDWR, 0o644)
    try:
        os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()}).encode())
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        try:
            os.link(tmp, lock)  # atomic, and fails if the name exists
        except FileExistsError:
            os.close(fd)
            return None
        return fd
    except BaseException:
        with contextlib.suppress(OSError):
            os.close(fd)
        raise
    finally:
        tmp.unlink(missing_ok=True)


def _take_over_if_stale(lock: Path) -> bool:
    """Remove ``lock`` if no live process holds it; False when one does."""
    try:
        fd = os.open(lock, os.O_RDWR)
    except FileNotFoundError:
        return True  # released meanwhile
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        with contextlib.suppress(FileNotFoundError):
            if os.stat(lock).st_ino == os.fstat(fd).st_ino:  # still the file we locked, not a newer claim
                os.unlink(lock)
        return True
    finally:
        os.close(fd)


@contextlib.contextmanager
def claim(path: Path, flag: str = "--out") -> Iterator[Path]:
    """Hold ``path`` for this process while the block runs; one-line error naming the holder if another has it.

    Missing parent directories are created for the lock file and removed again on release when
    they are still empty (so a command that then fails leaves nothing behind).
    """
    lock = lock_path(path)
    created = _created_parents(lock.parent / "x")
    fd = None
    try:
        for _ in range(20):  # each retry follows a stale lock removed or a claim released meanwhile
            try:
                fd = _publish(lock)
            except PermissionError:
                raise MotioncompError(f"{flag} {path}: cannot write in {lock.parent} (permission denied)") from None
            if fd is not None:
                break
            if not _take_over_if_stale(lock):
                raise MotioncompError(f"{flag} {path} is being written by {_owner(lock)}; wait for it to finish "
                                      "or choose another path")
        if fd is None:
            raise MotioncompError(f"{flag} {path}: could not claim {lock}")
        fault_point(f"claim:{Path(path).name}")
        yield lock
    finally:
        if fd is not None:
            with contextlib.suppress(FileNotFoundError):
                if os.stat(lock).st_ino == os.fstat(fd).st_ino:
                    os.unlink(lock)
            os.close(fd)
        for d in created:
            with contextlib.suppress(OSError):
                d.rmdir()  # only if empty: the command wrote nothing there
