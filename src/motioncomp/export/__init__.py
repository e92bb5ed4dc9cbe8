"""Export trajectory sets to other tools' dataset formats, and read such exports back.

Formats: ``lerobot`` (a LeRobot dataset, codebase v3.0). Importing this package is cheap (no
pyarrow): ``motioncomp.io.load_trajectories`` asks :func:`read_export` about every directory.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal

from motioncomp.errors import MotioncompError
from motioncomp.export.layout import is_lerobot_dir

if TYPE_CHECKING:
    from motioncomp.io import TrajectorySet

Format = Literal["lerobot"]
FORMATS: tuple[str, ...] = ("lerobot",)


def export_trajectories(source: Path, out: Path, fmt: str = "lerobot", *, fps: float | None = None,
                        overwrite: bool = False) -> Path:
    """Load the trajectory set at ``source`` (dataset dir or .npz) and write it at ``out`` in format ``fmt``."""
    from motioncomp.export.lerobot import write_lerobot
    from motioncomp.io import load_trajectories

    if fmt not in FORMATS:
        raise MotioncompError(f"unknown export format '{fmt}' (choose from: {', '.join(FORMATS)})")
    return write_lerobot(load_trajectories(source), out, fps=fps, overwrite=overwrite)


def read_export(path: Path) -> "TrajectorySet | None":
    """The trajectory set of the LeRobot dataset at ``path``, or None when ``path`` is not one."""
    if not is_lerobot_dir(Path(path)):
        return None
    from motioncomp.export.lerobot_read import read_lerobot

    return read_lerobot(Path(path))
