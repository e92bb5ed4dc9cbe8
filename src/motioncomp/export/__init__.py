"""Export trajectory sets to other tools' dataset formats, and read such exports back.

Formats: ``lerobot`` (a LeRobot dataset, codebase v3.0).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from motioncomp.errors import MotioncompError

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
