"""Checks every command runs on its arguments before doing work: seeds, counts and output paths.

Seeds are integers in [0, 2**32 - 1] everywhere (what ``numpy.random.SeedSequence`` and
``torch.Generator`` both take without remapping). Output rules (:func:`check_out`): a command
never writes over an output of another kind (dataset, run, trajectory file, report, figure, ...)
nor into a folder that holds something else, and replaces one of its own kind only with
``--overwrite``. This module imports nothing heavy, so bad arguments fail before torch loads.
"""

from __future__ import annotations

import math
import sys
import zipfile
from pathlib import Path

from motioncomp.errors import MotioncompError

SEED_MAX = 2**32 - 1

# Output kinds and how to recognise an existing one.
DATASET, TRAJECTORIES, RUN = "dataset directory", "trajectory file", "run directory"
STUDY, TOY2D = "reproduce output directory", "toy2d output directory"
_DIR_MARKERS = ((RUN, ("config.json", "train_state.pt", "model.safetensors")), (STUDY, ("stages.jsonl",)),
                (DATASET, ("episodes.npz", "meta.json")), (TOY2D, ("stats.json", "toy2d.png")))
_FILE_KINDS = {".png": "PNG figure", ".json": "JSON file", ".md": "Markdown file", ".npy": "array file"}


def check_seed(seed: int, flag: str = "--seed") -> int:
    """``seed`` if it is an integer in [0, 2**32 - 1], else a one-line error naming ``flag``."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX:
        raise MotioncompError(f"{flag} must be an integer from 0 to {SEED_MAX}, got {seed}")
    return seed


def check_positive(value, flag: str, allow_none: bool = False, minimum: float = 1) -> None:
    """One-line error unless ``value`` >= ``minimum`` (and finite); ``None`` passes when ``allow_none``."""
    if value is None and allow_none:
        return
    if value is None or not (isinstance(value, (int, float)) and math.isfinite(value) and value >= minimum):
        bound = "> 0" if minimum == 1 else f">= {minimum:g}"
        raise MotioncompError(f"{flag} must be {bound}, got {value}")


def check_finite(value: float, flag: str, positive: bool = False) -> None:
    """One-line error unless ``value`` is a finite number (and > 0 when ``positive``)."""
    if not math.isfinite(value) or (positive and not value > 0):
        raise MotioncompError(f"{flag} must be a finite{' positive' if positive else ''} number, got {value}")


def warn(message: str) -> None:
    """Print ``motioncomp: warning: message`` on stderr."""
    print(f"motioncomp: warning: {message}", file=sys.stderr)


def _is_trajectory_npz(path: Path) -> bool:
    try:
        with zipfile.ZipFile(path) as z:
            return "q.npy" in z.namelist()
    except (zipfile.BadZipFile, OSError):
        return False


def output_kind(path: Path) -> str | None:
    """What is at ``path``: None (nothing), 'empty directory', a kind named in this module, or 'file'/'directory'."""
    path = Path(path)
    if path.is_dir():
        names = {p.name for p in path.iterdir()}
        if not names:
            return "empty directory"
        return next((kind for kind, marks in _DIR_MARKERS if names & set(marks)), "directory")
    if path.exists() or path.is_symlink():
        if path.suffix == ".npz" and _is_trajectory_npz(path):
            return TRAJECTORIES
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


def check_out(path: Path, kind: str, overwrite: bool = False, flag: str = "--out", reuse: bool = False) -> Path:
    """Check that ``path`` may receive an output of ``kind``; one-line errors say what is in the way.

    Nothing there, or an empty directory for a directory kind: fine. One of ``kind`` already there:
    fine with ``overwrite`` (or ``reuse``, for outputs that are updated in place), else an error
    asking for ``--overwrite``. Anything else, or a file where a parent directory should be: error.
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
        raise MotioncompError(f"{flag} {path} is an existing {kind}: pass --overwrite to replace it")
    raise MotioncompError(f"{flag} {path} is an existing {existing}; a {kind} is never written over it, "
                          f"choose another {flag}")
