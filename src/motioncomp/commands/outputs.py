"""Output rules every command checks before it writes: what is already at ``--out`` and whether it may be replaced.

A command never writes over an output of another kind (dataset, run, trajectory file, report,
figure, ...) nor into a folder that holds something else, and replaces one of its own kind only
with ``--overwrite`` (:func:`check_out`). No output is, lies inside or contains one of the
command's inputs, and no two of its outputs are one path (:func:`check_apart`). While a command
writes, it holds a claim on each output (:func:`claimed`), so a second process writing the same
output is refused. This module imports nothing heavy, so bad arguments fail before torch loads.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import zipfile
from pathlib import Path
from typing import Callable, Iterator, Sequence

from motioncomp.runtime.claims import claim
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import resolved

# Output kinds and how to recognise an existing one.
DATASET, TRAJECTORIES, RUN = "dataset directory", "trajectory file", "run directory"
STUDY, TOY2D = "reproduce output directory", "toy2d output directory"
EXECUTION, VIDEO = "execution record", "MP4 video"
_DIR_MARKERS = ((RUN, ("config.json", "train_state.pt", "model.safetensors")), (STUDY, ("stages.jsonl",)),
                (DATASET, ("episodes.npz", "meta.json")), (TOY2D, ("stats.json", "toy2d.png")))
_FILE_KINDS = {".png": "PNG figure", ".json": "JSON file", ".md": "Markdown file", ".npy": "array file",
               ".mp4": VIDEO}


def _npz_kind(path: Path) -> str:
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
    except (zipfile.BadZipFile, OSError):
        return "file"
    return EXECUTION if "q_sim.npy" in names else TRAJECTORIES if "q.npy" in names else "file"


def output_kind(path: Path) -> str | None:
    """What is at ``path``: None (nothing), 'empty directory', a kind named in this module, or 'file'/'directory'."""
    path = Path(path)
    if path.is_dir():
        names = {p.name for p in path.iterdir()}
        if not names:
            return "empty directory"
        return next((kind for kind, marks in _DIR_MARKERS if names & set(marks)), "directory")
    if path.exists() or path.is_symlink():
        if path.suffix == ".npz":
            return _npz_kind(path)
        return _FILE_KINDS.get(path.suffix, "file")
    return None


def trajectory_kind(path: Path, flag: str = "--out") -> str:
    """The kind a trajectory set written at ``path`` has: a ``.npz`` file, or a dataset dir (no suffix)."""
    path = Path(path)
    if path.suffix == ".npz":
        return TRAJECTORIES
    if path.suffix:
        raise MotioncompError(f"{flag} {path}: use a .npz file or a directory name without a suffix, not '{path.suffix}'")
    return DATASET


def check_out(path: Path, kind: str, overwrite: bool = False, flag: str = "--out", reuse: bool = False,
              name: str | None = None) -> Path:
    """Check that ``path`` may receive an output of ``kind``; one-line errors say what is in the way.

    Nothing there, or an empty directory for a directory kind: fine. One of ``kind`` already there:
    fine with ``overwrite`` (or ``reuse``, for outputs that are updated in place), else an error
    asking for ``--overwrite``. Anything else, or a file where a parent directory should be: error. ``name``
    calls the output so in the messages where ``kind`` would not (train-many's stage cache is a STUDY kind).
    """
    path = Path(path)
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise MotioncompError(f"{flag} {path}: {parent} is a file, not a directory")
    existing = output_kind(path)
    is_dir_kind = kind in (DATASET, RUN, STUDY, TOY2D)
    if existing is None or (existing == "empty directory" and is_dir_kind):
        return path
    if existing == kind:
        if overwrite or reuse:
            return path
        raise MotioncompError(f"{flag} {path} is an existing {name or kind}: pass --overwrite to replace it")
    raise MotioncompError(f"{flag} {path} is an existing {existing}; the {name or kind} is never written over it, "
                          f"choose another {flag}")


Named = Sequence[tuple[str, "Path | None"]]  # (flag or metavar, path); None: not given


def _relation(a: Path, b: Path) -> str | None:
    """How the resolved path ``a`` stands to ``b``: 'is', 'lies inside', 'contains' or None."""
    if a == b:
        return "is"
    return "lies inside" if b in a.parents else "contains" if a in b.parents else None


def check_apart(inputs: Named, outputs: Named) -> None:
    """One-line error when an output is, lies inside or contains an input, or two outputs are (in) one path.

    Paths are compared resolved (symlinks followed), so another spelling of a path is the same path.
    """
    given_in = [(flag, Path(p), resolved(p, flag)) for flag, p in inputs if p is not None]
    given_out = [(flag, Path(p), resolved(p, flag)) for flag, p in outputs if p is not None]
    for i, (flag, path, real) in enumerate(given_out):
        for in_flag, in_path, in_real in given_in:
            if how := _relation(real, in_real):
                raise MotioncompError(f"{flag} {path} {how} the input {in_flag} {in_path}: writing it would "
                                      "change an input; choose a path outside every input")
        for other_flag, other, other_real in given_out[:i]:
            if how := _relation(real, other_real):
                raise MotioncompError(f"{flag} {path} {how} {other_flag} {other}: give each output its own path")


def _state(path: Path) -> tuple | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_ino, st.st_mtime_ns, st.st_size


@contextlib.contextmanager
def claimed(outputs: Named, check: Callable[[], None] = lambda: None) -> Iterator[None]:
    """Run ``check`` (a command's argument checks), then claim every output for this process while the block runs.

    A second process claiming one of them meanwhile gets a one-line error naming this one
    (:func:`motioncomp.runtime.claims.claim`). An output that changed between ``check`` and the
    claim (another process finished writing it) is refused too, since ``check`` judged the old one.
    """
    given = [(flag, Path(p)) for flag, p in outputs if p is not None]
    before = [_state(p) for _, p in given]
    check()
    with contextlib.ExitStack() as stack:
        for (flag, path), state in zip(given, before):
            stack.enter_context(claim(path, flag))
            if _state(path) != state:
                raise MotioncompError(f"{flag} {path} was written by another process while this one started; "
                                      "run the command again")
        yield


_HELD = contextlib.ExitStack()  # the claims a CLI command holds until it returns


def hold_outputs(outputs: Named, check: Callable[[], None] = lambda: None) -> None:
    """:func:`claimed` for a CLI command: run ``check``, claim ``outputs``, and hold them until
    :func:`release_outputs`, which the CLI's ``main`` calls when the command ends (or at exit)."""
    atexit.register(release_outputs)  # for a command called without main; unregistered on release
    _HELD.enter_context(claimed(outputs, check))


def release_outputs() -> None:
    """Release every claim :func:`hold_outputs` took."""
    atexit.unregister(release_outputs)
    _HELD.close()
