"""Export trajectory sets to other tools' dataset formats, and read such exports back.

Formats: ``lerobot`` (a LeRobot dataset, codebase v3.0). Importing this package is cheap (no
pyarrow): its reader, :data:`LEROBOT_READER`, is registered with the trajectory-set readers through
the ``motioncomp.trajectory_readers`` entry point, so ``load_trajectories`` reads LeRobot exports.
Also here: writers of already-timed trajectories (``ros2``: MCAP bags; ``streams``: 1 kHz CSV/.npz),
which ``motioncomp.commands.exports`` feeds with ``execute``'s timing, and the import of outside
demonstrations (``demo_readers``, ``demos``).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal

from motioncomp.export.layout import INFO_PATH
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories.readers import TrajectoryReader

if TYPE_CHECKING:
    from motioncomp.trajectories import TrajectorySet

Format = Literal["lerobot"]
FORMATS: tuple[str, ...] = ("lerobot",)


def export_trajectories(source: Path, out: Path, fmt: str = "lerobot", *, fps: float | None = None,
                        overwrite: bool = False) -> Path:
    """Load the trajectory set at ``source`` (dataset dir or .npz) and write it at ``out`` in format ``fmt``."""
    from motioncomp.export.lerobot import write_lerobot
    from motioncomp.trajectories import load_trajectories

    if fmt not in FORMATS:
        raise MotioncompError(f"unknown export format '{fmt}' (choose from: {', '.join(FORMATS)})")
    return write_lerobot(load_trajectories(source), out, fps=fps, overwrite=overwrite)


def _read_lerobot(path: Path) -> "TrajectorySet":
    from motioncomp.export.lerobot_read import read_lerobot  # lazy: pyarrow

    return read_lerobot(Path(path))


def _has_info(path: Path) -> bool:
    """A directory with ``meta/info.json`` is read as LeRobot, so a broken info.json is reported as such."""
    return Path(path).is_dir() and (Path(path) / INFO_PATH).is_file()


LEROBOT_READER = TrajectoryReader("lerobot", _has_info, _read_lerobot)
