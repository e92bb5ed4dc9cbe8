"""CLI command ``export``: a trajectory set in another tool's dataset format."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import tyro

from motioncomp.export import Format


def export(
    input: Annotated[Path, tyro.conf.Positional, tyro.conf.arg(metavar="INPUT")],
    out: Path,
    format: Format = "lerobot",
    fps: float | None = None,
    overwrite: bool = False,
) -> None:
    """Export a dataset dir or trajectory .npz as a LeRobot dataset (codebase v3.0).

    One trajectory is one episode: observation.state is the joint position, action the next one.
    Read it back with LeRobotDataset(repo_id, root=OUT); motioncomp plot/evaluate accept OUT too.

    Args:
        input: A dataset dir or trajectory .npz file.
        out: Output directory (written atomically).
        format: Output format.
        fps: Frames per second (default: 1/dt of the trajectory set).
        overwrite: Replace an existing export at OUT (never anything else).
    """
    from motioncomp.commands.checks import check_export
    from motioncomp.commands.outputs import hold_outputs

    hold_outputs([("--out", out)], lambda: check_export(input, out))
    from motioncomp.export import export_trajectories

    path = export_trajectories(input, out, format, fps=fps, overwrite=overwrite)
    print(f"wrote LeRobot dataset {path}")


COMMANDS: dict = {"export": export}
