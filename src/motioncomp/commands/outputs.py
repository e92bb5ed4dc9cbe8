"""Output rules every command checks before it writes: what is already at ``--out`` and whether it may be replaced.

A command never writes over an output of another kind (dataset, run, trajectory file, report,
figure, ...) nor into a folder that holds something else, and replaces one of its own kind only
with ``--overwrite`` (:func:`check_out`). This module imports nothing heavy, so bad arguments fail
before torch loads.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from motioncomp.runtime.errors import MotioncompError

# Output kinds and how to recognise an existing one.
DATASET, TRAJECTORIES, RUN = "dataset directory", "trajectory file", "run directory"
STUDY, TOY2D = "reproduce output directory", "toy2d output directory"
_DIR_MARKERS = ((RUN, ("config.json", "train_state.pt", "model.safetensors")), (STUDY, ("stages.jsonl",)),
                (DATASET, ("episodes.npz", "meta.json")), (TOY2D, ("stats.json", "toy2d.png")))
_FILE_KINDS = {".png": "PNG figure", ".json": "JSON file", ".md": "Markdown file", ".npy": "array file"}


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
