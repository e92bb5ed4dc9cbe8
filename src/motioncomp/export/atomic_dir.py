"""Write a whole directory atomically: build it beside its target, then rename it into place."""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Callable

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.faults import fault_point
from motioncomp.runtime.files import remove_stale_temporaries, temp_name


def _check_target(out: Path, overwrite: bool, replaceable: Callable[[Path], bool], what: str) -> None:
    if not (out.exists() or out.is_symlink()):
        return
    if not overwrite:
        raise MotioncompError(f"{out} already exists (pass --overwrite to replace it)")
    if out.is_symlink() or not out.is_dir():
        raise MotioncompError(f"{out} exists and is not a directory; not replacing it")
    if any(out.iterdir()) and not replaceable(out):
        raise MotioncompError(f"{out} exists and is not {what}; not replacing it, even with --overwrite")


def write_dir_atomically(out: Path, build: Callable[[Path], None], *, overwrite: bool = False,
                         replaceable: Callable[[Path], bool] = lambda p: False, what: str = "ours") -> Path:
    """Run ``build(tmp)`` on a fresh temporary sibling of ``out``, then rename it to ``out``.

    An existing ``out`` is refused unless ``overwrite``, and even then only an empty directory or
    one for which ``replaceable(out)`` holds is replaced (``what`` names such a directory in the
    error). On any failure the temporary directory is removed and ``out`` is left as it was; the
    temporaries of a writer that was killed are removed the next time ``out`` is written.
    """
    out = Path(out)
    _check_target(out, overwrite, replaceable, what)
    out.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out.parent, (out.name,))
    tmp = temp_name(out)
    old = tmp.with_suffix(".old")
    tmp.mkdir()  # unlike mkdtemp, mkdir gives the usual permissions
    moved = False
    try:
        build(tmp)
        fault_point(f"atomic-dir:{out.name}")
        if out.exists():
            os.replace(out, old)
            moved = True
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if moved and not out.exists():
            os.replace(old, out)  # put the previous export back
        raise
    if moved:
        shutil.rmtree(old, ignore_errors=True)
    return out
