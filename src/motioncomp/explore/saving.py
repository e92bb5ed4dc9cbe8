"""What the explorer's Save buttons may write: .npz trajectory files and .json scene files under one save
directory, never over a file unasked.

The name in the GUI's text field comes from whoever can reach the server, so it is treated as
untrusted: an absolute path, a ``..`` component, or a name whose resolved path (symlinks followed)
leaves the save directory is refused, as are missing directories and any existing file unless
the GUI's "overwrite existing" box is ticked.
"""

from __future__ import annotations

from pathlib import Path, PurePath

from motioncomp.commands.outputs import TRAJECTORIES, check_out
from motioncomp.runtime.claims import claim
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene import Scene, save_scene


def save_target(save_dir: Path, name: str, suffix: str = ".npz", what: str = "a trajectory file") -> Path:
    """The path under ``save_dir`` that the GUI's file ``name`` (ending in ``suffix``, the file being ``what``)
    means; a one-line error if it leaves the directory."""
    name = name.strip()
    pure = PurePath(name)
    if not name or pure.is_absolute() or name.startswith("~"):
        raise MotioncompError(f"save: give a file name relative to the save directory, not '{name}'")
    if ".." in pure.parts:
        raise MotioncompError(f"save: '{name}' leaves the save directory ('..' is not allowed)")
    if pure.suffix != suffix:
        raise MotioncompError(f"save: '{name}': Save writes {what}, name it *{suffix}")
    root = Path(save_dir).resolve()
    path = (root / pure).resolve()
    if root not in path.parents:
        raise MotioncompError(f"save: '{name}' leads outside the save directory {root} (through a symlink)")
    if not path.parent.is_dir():
        raise MotioncompError(f"save: no directory {path.parent.relative_to(root)} in the save directory")
    return path


def check_save_targets(paths: list[Path], overwrite: bool) -> None:
    """One-line error if any of ``paths`` exists and ``overwrite`` is not confirmed (or it is not ours to replace)."""
    for path in paths:
        if path.exists() or path.is_symlink():
            if not overwrite:
                raise MotioncompError(f"save: {path.name} exists; tick 'overwrite existing' to replace it")
            kind = {".npz": TRAJECTORIES, ".json": "JSON file"}.get(path.suffix, "array file")
            check_out(path, kind, overwrite=True, flag="save")


def save_request(engine, req, save_dir: Path, name: str, overwrite: bool = False) -> tuple[Path, str]:
    """Save ``req``'s samples (``engine.save``) as ``name`` under ``save_dir``; returns the path and the command.

    Refuses (one-line :class:`MotioncompError`, nothing written) a name outside ``save_dir`` and, unless
    ``overwrite``, an existing file, including the q0 file written beside it for random or joint starts.
    """
    out = save_target(save_dir, name)
    obs = engine.obs_argument(req, out)
    beside = [p for p in (Path(obs) if obs.endswith(".npy") else None, engine.scene_file(req, out)) if p]
    check_save_targets([out, *beside], overwrite)
    with claim(out, "save"):
        return out, engine.save(req, out)


def save_scene_file(save_dir: Path, name: str, scene: Scene, overwrite: bool = False) -> Path:
    """Write ``scene`` (the versioned scene format, atomically) as ``name`` (*.json) under ``save_dir``; the same
    refusals as :func:`save_request`. Returns the path."""
    out = save_target(save_dir, name, ".json", "a scene file")
    check_save_targets([out], overwrite)
    with claim(out, "save"):
        save_scene(out, scene)
    return out
