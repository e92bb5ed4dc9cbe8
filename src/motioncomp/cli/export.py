"""CLI command ``export``: a trajectory set in another tool's format (LeRobot, libfranka stream, ROS 2 bag)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import tyro

from motioncomp.commands.exports import ExportFormat


def export(
    input: Annotated[Path, tyro.conf.Positional, tyro.conf.arg(metavar="INPUT")],
    out: Path,
    format: ExportFormat = "lerobot",
    fps: float | None = None,
    speed: float = 1.0,
    topic: str | None = None,
    skip_infeasible: bool = False,
    overwrite: bool = False,
) -> None:
    """Export a dataset dir or trajectory .npz as a LeRobot dataset, a 1 kHz libfranka stream or a ROS 2 bag.

    lerobot (codebase v3.0): one trajectory is one episode, observation.state the joint position,
    action the next one; read it with LeRobotDataset(repo_id, root=OUT); plot/evaluate accept OUT.
    csv / npz: per trajectory the 1 kHz joint position, velocity and acceleration stream that
    `motioncomp execute` commands (toppra under the FR3's limits at --speed, jerk-limited), from
    rest to rest, with a header naming units and limits. ros2: the same streams as
    trajectory_msgs/msg/JointTrajectory messages (joints fr3_joint1..7), one per trajectory, in an
    MCAP bag (`ros2 bag play OUT`). A trajectory that cannot be timed within the limits is an
    error unless --skip-infeasible, which leaves it out and says which and why. onnx: INPUT is a
    run directory; its denoising network (inputs x, t, q0) with config.json and normalisation.json,
    for `sample`/`compose --backend onnxruntime`.

    Args:
        input: A dataset dir or trajectory .npz file (onnx: a run directory).
        out: Output directory (lerobot, onnx) or file (.csv, .npz, .mcap), written atomically.
        format: Output format.
        fps: Frames per second of a LeRobot export (default: 1/dt of the trajectory set).
        speed: Time the streams at this multiple of the limits (velocity x speed, acceleration x speed^2).
        topic: ROS 2 topic of the trajectories (default /fr3_arm_controller/joint_trajectory).
        skip_infeasible: Leave out trajectories that cannot be timed within the FR3's limits.
        overwrite: Replace an existing export at OUT (never anything else).
    """
    from motioncomp.commands.checks import check_export
    from motioncomp.commands.outputs import hold_outputs

    hold_outputs([("--out", out)], lambda: check_export(input, out))
    from motioncomp.commands.exports import export_any

    print(export_any(input, out, format, fps=fps, speed=speed, topic=topic, skip_infeasible=skip_infeasible,
                     overwrite=overwrite))


COMMANDS: dict = {"export": export}
