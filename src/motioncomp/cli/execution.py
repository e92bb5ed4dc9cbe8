"""``motioncomp execute``: run trajectories on the FR3 in MuJoCo physics and check they are executable."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import tyro

from motioncomp.execution.simulate import SETTLE_S


def execute(
    input: Annotated[Path, tyro.conf.Positional, tyro.conf.arg(metavar="INPUT")],
    out: Path,
    speed: float = 1.0,
    json: Path | None = None,
    video: Path | None = None,
    video_count: int = 4,
    settle: float = SETTLE_S,
    limit_jerk: bool = True,
    overwrite: bool = False,
    progress: bool = True,
    scene: Path | None = None,
    obstacle: Annotated[tuple[str, ...], tyro.conf.UseAppendAction] = (),
    table: Optional[float] = None,
) -> None:
    """Time-parameterise each trajectory under the FR3's limits and run it in MuJoCo physics at 1 kHz.

    The controller is joint impedance with inverse-dynamics feedforward and torques clipped to the
    FR3's limits. Each trajectory is recorded (duration, tracking error, collisions, joint-limit margin,
    torque saturation, jerk) and called executable when nothing is violated and the end effector
    stays within 5 mm of the commanded path.

    Args:
        input: Trajectory set (dataset dir or .npz).
        out: Output .npz of per-trajectory records and the commanded and simulated joint streams.
        speed: Run at this multiple of the limits (velocity x speed, acceleration x speed^2).
        json: Also write the summary (fraction executable, medians) to this JSON file.
        video: Render the first --video-count physics rollouts, in real time, to this MP4 (in a scene: its obstacles
            drawn, and a rollout that touches one held at its first contact, marked red).
        video_count: Number of rollouts side by side in the video.
        settle: Seconds of holding the last state after each motion, included in tracking.
        limit_jerk: Smooth toppra's timing to the FR3's jerk limit (off: command toppra's timing as is).
        overwrite: Replace an existing --out (and --json, --video).
        progress: Show a progress bar.
        scene: Scene file (docs/scenes.md): its obstacles and table are in the physics; contacts with them are
            obstacle_collision.
        obstacle: An obstacle sphere:X,Y,Z,R or box:X,Y,Z,HX,HY,HZ (m, FR3 base frame; repeatable; adds to --scene).
        table: Height (m) of a table plane (replaces the scene's).
    """
    from motioncomp.commands.checks import check_execute
    from motioncomp.commands.outputs import hold_outputs

    hold_outputs([("--out", out), ("--json", json), ("--video", video)],
                 lambda: check_execute(input, out, json, video, overwrite, video_count, scene))
    from motioncomp.commands.scene_flags import flags_scene

    physics_scene = flags_scene(scene, obstacle, table)
    from motioncomp.execution import execute_file, format_summary, load_result

    summary = execute_file(input, out, speed=speed, json_path=json, settle_s=settle, limit_jerk=limit_jerk,
                           overwrite=overwrite, progress=progress, scene=physics_scene)
    print(f"wrote {out}: {format_summary(summary)}")
    if video is not None:
        from motioncomp.viz.physics_video import stream_labels, write_physics_video

        result = load_result(out)
        write_physics_video(video, result.q_sim, result.length, result.dt, count=video_count,
                            labels=stream_labels(result.length, result.dt), scene=physics_scene,
                            collided=result.records["obstacle_collision"])
        print(f"wrote {video}")


COMMANDS = {"execute": execute}
