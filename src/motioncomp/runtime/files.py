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


def read_json(path: Path) -> dict:
    """Read a JSON object, raising a one-line :class:`MotioncompError` if missing or corrupt."""
    path = Path(path)
    if not path.is_file():
        raise MotioncompError(f"file not found: {path}")
    try:
        return json.loads(path.read_text())
    except PermissionError:
        raise MotioncompError(f"cannot read {path}: permission denied") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise MotioncompError(f"corrupt JSON file {path}: {e}") from None
