"""``motioncomp export``: a trajectory set as a LeRobot dataset, a libfranka stream or a ROS 2 bag; a run as ONNX.

The timed formats (``csv``, ``npz``, ``ros2``) carry, per trajectory, the 1 kHz stream that
``motioncomp execute`` commands (:func:`command_stream`: ``execution.reference``'s toppra timing
under the FR3's limits at ``speed``, jerk-limited), with one rest row before and after it so the
stream starts and ends with zero velocity and acceleration. A trajectory whose stream leaves the
FR3's (unscaled) limits, or that toppra cannot time, is not written (:func:`time_set` says which
and why); without ``skip_infeasible`` any such trajectory is a one-line error and nothing is written.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Literal

import numpy as np

from motioncomp.commands.outputs import DATASET, RUN, STUDY, TOY2D, output_kind
from motioncomp.robot.limits import LIMIT_TOLERANCE, JointLimits, fr3_limits
from motioncomp.robot.timing import TimedTrajectory
from motioncomp.runtime.errors import MotioncompError

ExportFormat = Literal["lerobot", "csv", "npz", "ros2", "onnx"]
TIMED_SUFFIX = {"csv": ".csv", "npz": ".npz", "ros2": ".mcap"}
MCAP_MAGIC = b"\x89MCAP0\r\n"
STREAM_ARRAYS = {f"{k}.npy" for k in ("trajectory", "step", "t", "position", "velocity", "acceleration", "header")}


def command_stream(path: np.ndarray, limits: JointLimits, speed: float, dt: float) -> TimedTrajectory:
    """The stream ``execute`` commands for ``path`` (L+1, dof) at ``speed``, between two rest rows, every ``dt``."""
    from motioncomp.execution.reference import reference

    ref, _ = reference(path, limits, speed, dt)
    zero = np.zeros((1, ref.q.shape[1]))
    q = np.concatenate([ref.q[:1], ref.q, ref.q[-1:]])
    return TimedTrajectory(np.arange(len(q)) * dt, q, np.concatenate([zero, ref.qd, zero]),
                           np.concatenate([zero, ref.qdd, zero]))


def limit_violation(s: TimedTrajectory, limits: JointLimits, dt: float) -> str | None:
    """Why the stream ``s`` breaks ``limits`` between two consecutive rows (or in a row), or None if it does not."""
    margin = float(limits.margin(s.q).min())
    if margin < 0:
        return f"leaves the joint limits by {-margin:.4f} rad"
    checks = (("velocity", np.abs(np.diff(s.q, axis=0)) / dt, limits.velocity, "rad/s"),
              ("velocity", np.abs(s.qd), limits.velocity, "rad/s"),
              ("acceleration", np.abs(np.diff(s.qd, axis=0)) / dt, limits.acceleration, "rad/s^2"),
              ("acceleration", np.abs(s.qdd), limits.acceleration, "rad/s^2"),
              ("jerk", np.abs(np.diff(s.qdd, axis=0)) / dt, limits.jerk, "rad/s^3"))
    for name, value, limit, unit in checks:
        ratio = value / limit
        if ratio.max() > 1 + LIMIT_TOLERANCE:
            joint = int(np.unravel_index(ratio.argmax(), ratio.shape)[1])
            return f"{name} {value.max():.4g} {unit} over joint {joint + 1}'s limit {limit[joint]:.4g}"
    return None


def time_set(q: np.ndarray, speed: float = 1.0, dt: float = 1e-3,
             limits: JointLimits | None = None) -> tuple[list[tuple[int, TimedTrajectory]], dict[int, str]]:
    """Each path of ``q`` (N, L+1, dof) as its command stream, or the reason it has none within ``limits``."""
    limits = limits or fr3_limits()
    limits.scaled(speed)  # one-line error for a bad speed before any work
    timed, skipped = [], {}
    for i, path in enumerate(np.asarray(q, dtype=np.float64)):
        try:
            stream = command_stream(path, limits, speed, dt)
        except MotioncompError as e:
            skipped[i] = f"timing: {e}"
            continue
        why = limit_violation(stream, limits, dt)
        if why is None:
            timed.append((i, stream))
        else:
            skipped[i] = why
    return timed, skipped


def skipped_line(skipped: dict[int, str], n: int) -> str:
    """'k of n trajectories cannot be timed within the FR3's limits: 3 (why), ...' (the first three named)."""
    named = "; ".join(f"{i} ({why})" for i, why in list(skipped.items())[:3])
    more = f"; and {len(skipped) - 3} more" if len(skipped) > 3 else ""
    return f"{len(skipped)} of {n} trajectories cannot be timed within the FR3's limits: {named}{more}"


def check_timed_out(out: Path, fmt: str, overwrite: bool) -> Path:
    """``out`` may receive a ``fmt`` stream or bag: the right suffix, not inside or over another kind of output."""
    out = Path(out)
    suffix = TIMED_SUFFIX[fmt]
    if out.suffix != suffix:
        raise MotioncompError(f"--out {out}: a {fmt} export is a {suffix} file")
    for parent in out.parents:
        kind = output_kind(parent) if parent.exists() else None
        if parent.exists() and not parent.is_dir():
            raise MotioncompError(f"--out {out}: {parent} is a file, not a directory")
        if kind in (DATASET, RUN, STUDY, TOY2D):
            raise MotioncompError(f"--out {out} is inside an existing {kind} ({parent}); choose another --out")
    if out.is_dir():
        raise MotioncompError(f"--out {out} is an existing directory; a {fmt} export is a {suffix} file")
    if (out.exists() or out.is_symlink()) and not is_timed_export(out, fmt):
        raise MotioncompError(f"--out {out} exists and is not a motioncomp {fmt} export; not replacing it, "
                              "even with --overwrite")
    if out.exists() and not overwrite:
        raise MotioncompError(f"--out {out} already exists (pass --overwrite to replace it)")
    return out


def is_timed_export(path: Path, fmt: str) -> bool:
    """Whether ``path`` is a regular file that a ``fmt`` export of this package wrote, by its marker: the CSV's
    first comment line, the .npz's stream arrays and header, the bag's MCAP magic and metadata topic. A symlink is
    judged by what it points at (the export replaces the link, never its target)."""
    from motioncomp.export.ros2 import METADATA_TOPIC
    from motioncomp.export.streams import CSV_MARK

    path = Path(path)
    if not path.is_file():
        return False
    if fmt == "npz":
        try:
            with zipfile.ZipFile(path) as z:
                return STREAM_ARRAYS <= set(z.namelist())
        except (zipfile.BadZipFile, OSError):
            return False
    try:
        with open(path, "rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return False
    if fmt == "csv":
        return head.startswith(CSV_MARK.encode())
    return head.startswith(MCAP_MAGIC) and METADATA_TOPIC.encode() in head


def export_timed(source: Path, out: Path, fmt: str, *, speed: float = 1.0, topic: str | None = None,
                 skip_infeasible: bool = False, overwrite: bool = False) -> str:
    """Time every trajectory of ``source`` and write the ``fmt`` (csv, npz, ros2) export at ``out``; a summary line."""
    from motioncomp.export import ros2, streams
    from motioncomp.export.lerobot import joint_names
    from motioncomp.execution.controller import CONTROL_DT
    from motioncomp.trajectories import load_trajectories

    out = check_timed_out(out, fmt, overwrite)
    if topic is not None and fmt != "ros2":
        raise MotioncompError("--topic applies to --format ros2 only")
    topic = ros2.check_topic(ros2.DEFAULT_TOPIC if topic is None else topic)  # '' is no topic, not the default
    ts = load_trajectories(source)
    limits = fr3_limits()
    timed, skipped = time_set(ts.q, speed, CONTROL_DT, limits)
    if skipped and not skip_infeasible:
        raise MotioncompError(skipped_line(skipped, len(ts)) + "; nothing written (pass --skip-infeasible to "
                              "write the others)")
    if not timed:
        raise MotioncompError(f"none of the {len(ts)} trajectories can be timed within the FR3's limits; nothing written")
    meta = {"source": str(Path(source).resolve()), "source_meta": ts.meta, "speed": speed, "format": fmt,
            "joint_names": joint_names(), "written": [i for i, _ in timed],
            "skipped": {str(i): why for i, why in skipped.items()}}
    header = streams.stream_header(limits, CONTROL_DT, meta)
    if fmt == "ros2":
        ros2.write_ros2_bag(out, timed, joint_names(), topic, header)
    else:
        (streams.write_stream_csv if fmt == "csv" else streams.write_stream_npz)(out, timed, header)
    note = f"; not written: {skipped_line(skipped, len(ts))}" if skipped else ""
    return f"wrote {len(timed)} timed trajectories to {out} ({fmt}, speed {speed:g}){note}"


def export_any(source: Path, out: Path, fmt: str, *, fps: float | None = None, speed: float = 1.0,
               topic: str | None = None, skip_infeasible: bool = False, overwrite: bool = False) -> str:
    """``motioncomp export``: write ``source`` (a trajectory set, or a run for ``onnx``) as ``fmt``; a summary line."""
    if fps is not None and fmt != "lerobot":
        raise MotioncompError("--fps applies to --format lerobot only")
    if fmt not in TIMED_SUFFIX and (speed != 1.0 or topic is not None or skip_infeasible):
        raise MotioncompError("--speed, --topic and --skip-infeasible apply to --format csv, npz and ros2 only")
    if fmt in TIMED_SUFFIX:
        return export_timed(source, out, fmt, speed=speed, topic=topic, skip_infeasible=skip_infeasible,
                            overwrite=overwrite)
    if fmt == "onnx":
        from motioncomp.deploy import export_onnx

        return f"wrote ONNX policy {export_onnx(source, out, overwrite=overwrite)}"
    from motioncomp.export import export_trajectories

    return f"wrote LeRobot dataset {export_trajectories(source, out, fmt, fps=fps, overwrite=overwrite)}"
