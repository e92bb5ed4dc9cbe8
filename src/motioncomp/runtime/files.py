"""Atomic file writes and JSON reading: the ground floor every layer writes its outputs through.

Every write goes to a temp file beside its target, is synced, then renamed over it, so a reader
(or a process killed mid-write) sees the old file or the new one, never a torn one.
"""

from __future__ import annotations

import glob
import json
import os
import re
import shutil
import stat
import sys
import tempfile
import uuid
from pathlib import Path
from typing import Any, Callable

import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.faults import fault_point


def temp_name(path: Path, suffix: str = ".tmp") -> Path:
    """A fresh temporary sibling of ``path``: ``.NAME.<pid>.<token><suffix>``; the pid tells a dead writer's apart."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:10]}{suffix}")


def _atomic_write(path: Path, write: Callable[[Any], None], mode: str = "wb") -> None:
    """Write via ``write(fileobj)`` into a temp file beside ``path``, then rename over it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path.parent, (path.name,))
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; give the usual permissions
        fault_point(f"atomic:{path.name}")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _stale(rest: str) -> bool:
    """Whether the temp named ``.NAME.<rest>`` is one of ours (``<pid>.<token>.tmp``, ``.tmp.<ext>``, ``.old``,
    or an older name without the pid) whose writer is dead."""
    m = _TEMP.fullmatch(rest)
    if m is None:
        return False  # not one of ours (another output's temp, say)
    return m[1] is None or not _alive(int(m[1]))  # a name without a pid predates them: its writer is gone


def remove_stale_temporaries(directory: Path, names: tuple[str, ...]) -> list[Path]:
    """Delete the temporaries that killed writers of ``names`` left in ``directory``; a live writer's are kept.

    Ours are ``.NAME.<pid>.<token>.tmp`` files (:func:`_atomic_write`), the same names with ``.tmp.<ext>``
    (videos) and ``.tmp``/``.old`` directories (whole-directory outputs), plus the older names without a pid.
    """
    removed = []
    for name in names:
        prefix, (stem, ext) = f".{name}.", os.path.splitext(name)
        stale = [p for p in Path(directory).glob(f"{glob.escape(prefix)}*") if _stale(p.name[len(prefix):])]
        legacy_video = Path(directory) / f".{stem}.tmp{ext}"  # the fixed name videos were written through
        if ext == ".mp4" and legacy_video.is_file():
            stale.append(legacy_video)
        for tmp in stale:
            if tmp.is_dir() and not tmp.is_symlink():
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                tmp.unlink(missing_ok=True)
            removed.append(tmp)
    return removed


_TEMP = re.compile(r"(?:(\d+)\.)?[A-Za-z0-9_]+\.(?:tmp(?:\.[A-Za-z0-9]+)?|old)")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file, then rename)."""
    _atomic_write(path, lambda f: f.write(data))


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    _atomic_write(path, lambda f: f.write(text), mode="w")


def atomic_write_json(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False, default=json_default) + "\n")


def atomic_save_npz(path: Path, **arrays: np.ndarray) -> None:
    """Save arrays to an uncompressed ``.npz`` at ``path`` atomically."""
    _atomic_write(path, lambda f: np.savez(f, **arrays))


def json_default(o: Any) -> Any:
    """JSON encoding of numpy scalars and arrays and of paths (``json.dumps(default=...)``)."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


MIB = 1 << 20
JSON_LIMIT = 64 * MIB  # read_json's default: far above any JSON file motioncomp writes


def _file_kind(mode: int) -> str:
    """What a non-regular file is, for a message."""
    for test, name in ((stat.S_ISDIR, "directory"), (stat.S_ISCHR, "character device"), (stat.S_ISBLK, "block device"),
                       (stat.S_ISFIFO, "FIFO"), (stat.S_ISSOCK, "socket")):
        if test(mode):
            return name
    return "special file"


def read_bytes_limited(path: Path, limit: int, what: str = "file") -> bytes:
    """The bytes of the regular file ``path``, refused with a one-line error naming ``what`` when it is missing,
    unreadable, a symlink loop, not a regular file (a device such as /dev/zero, a FIFO, a directory) or larger than
    ``limit`` bytes; at most ``limit + 1`` bytes are ever read, so a file that grows while read is refused too."""
    path = Path(path)
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise MotioncompError(f"{what} {path} is a {_file_kind(st.st_mode)}, not a regular file")
        if st.st_size > limit:
            raise MotioncompError(f"{what} {path} is {st.st_size / MIB:.1f} MiB, over the {limit / MIB:g} MiB "
                                  f"limit for a {what}")
        with open(path, "rb") as f:
            data = f.read(limit + 1)
    except FileNotFoundError:
        raise MotioncompError(f"{what} not found: {path}") from None
    except PermissionError:
        raise MotioncompError(f"cannot read {path}: permission denied") from None
    except OSError as e:  # a symlink loop (ELOOP), a name too long, an I/O error
        raise MotioncompError(f"cannot read {what} {path}: {e.strerror or e}") from None
    if len(data) > limit:
        raise MotioncompError(f"{what} {path} is over the {limit / MIB:g} MiB limit for a {what}")
    return data


def read_text_limited(path: Path, limit: int, what: str = "file") -> str:
    """:func:`read_bytes_limited` decoded as UTF-8 (a leading BOM dropped), with a one-line error for other bytes."""
    data = read_bytes_limited(path, limit, what)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise MotioncompError(f"{what} {path} is not UTF-8 text (byte {e.start}: {data[e.start:e.start + 1]!r})"
                              ) from None


def parse_json(text: str, what: str) -> Any:
    """``json.loads(text)`` with one-line errors ``"{what}: reason"``: invalid JSON, nesting too deep for the
    parser (a RecursionError) and integers too long to convert (Python's int digit limit)."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise MotioncompError(f"{what}: {e.msg} (line {e.lineno}, column {e.colno})") from None
    except RecursionError:
        raise MotioncompError(f"{what}: nested too deeply to read") from None
    except ValueError:  # int() past sys.get_int_max_str_digits()
        digits = sys.get_int_max_str_digits()
        raise MotioncompError(f"{what}: a number with too many digits ({digits} at most)") from None


def read_json(path: Path, limit: int = JSON_LIMIT, what: str = "file") -> Any:
    """Read a JSON document, at most ``limit`` bytes, raising a one-line :class:`MotioncompError` if missing, not a
    regular file, too large or corrupt (:func:`read_text_limited`, :func:`parse_json`)."""
    path = Path(path)
    return parse_json(read_text_limited(path, limit, what), f"corrupt JSON file {path}")


def resolved(path: Path, flag: str = "path") -> Path:
    """``path`` resolved (symlinks followed), with a one-line error for a symlink loop instead of a RuntimeError."""
    try:
        return Path(path).resolve()
    except (RuntimeError, OSError) as e:
        raise MotioncompError(f"{flag} {path}: cannot resolve it ({e})") from None
