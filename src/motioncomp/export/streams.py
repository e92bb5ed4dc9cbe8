"""Joint command streams for libfranka: one row per control period, as CSV or .npz.

A stream is a list of timed trajectories (``motioncomp.robot.timing.TimedTrajectory``), each
sampled every ``dt`` from rest to rest; the caller times them. Both formats hold the same rows:
``trajectory`` (its index in the source set), ``step``, ``t`` [s] from that trajectory's start,
then the joint positions ``q1..q7`` [rad], velocities ``qd1..qd7`` [rad/s] and accelerations
``qdd1..qdd7`` [rad/s²]. The CSV starts with ``#`` comment lines naming the source, the control
period, the units and the limits the stream keeps (:func:`header_lines`); the .npz holds the
columns as arrays (``position``, ``velocity``, ``acceleration``: (rows, dof)) and the same header
as a JSON string under ``header``. Numbers are written with 17 significant digits, so a CSV reads
back to the same float64 values.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.robot.limits import JointLimits
from motioncomp.robot.timing import TimedTrajectory
from motioncomp.runtime.files import atomic_save_npz, atomic_write_text, json_default

UNITS = {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2"}
CSV_MARK = "# motioncomp joint command stream"  # the CSV's first line starts so: export --overwrite replaces only these


def column_names(dof: int) -> list[str]:
    """The stream's columns: trajectory, step, t, then q, qd and qdd per joint (1-based)."""
    return ["trajectory", "step", "t"] + [f"{k}{j + 1}" for k in ("q", "qd", "qdd") for j in range(dof)]


def stream_header(limits: JointLimits, dt: float, meta: dict) -> dict:
    """What a stream records about itself: control period, units, the limits it keeps, and ``meta`` (source, speed, ...)."""
    return {"dt_s": dt, "units": UNITS,
            "limits": {"velocity_rad_s": limits.velocity, "acceleration_rad_s2": limits.acceleration,
                       "jerk_rad_s3": limits.jerk, "position_lower_rad": limits.lower,
                       "position_upper_rad": limits.upper, "source": limits.source},
            **meta}


def header_lines(header: dict) -> list[str]:
    """The CSV's comment lines: one ``# key: value`` per header entry, values as compact JSON."""
    lines = [f"{CSV_MARK} (one row per control period, each trajectory from rest to rest)"]
    for key, value in header.items():
        lines.append(f"# {key}: {json.dumps(value, default=json_default)}")
    return lines


def stream_rows(streams: Sequence[tuple[int, TimedTrajectory]]) -> np.ndarray:
    """All rows of ``streams`` ((index, timed trajectory) pairs) as one float64 array (rows, 3 + 3·dof)."""
    blocks = []
    for index, s in streams:
        k = len(s.t)
        blocks.append(np.column_stack([np.full(k, index), np.arange(k), s.t, s.q, s.qd, s.qdd]))
    return np.concatenate(blocks) if blocks else np.zeros((0, 3))


def write_stream_csv(path: Path, streams: Sequence[tuple[int, TimedTrajectory]], header: dict) -> Path:
    """Write ``streams`` to the CSV ``path`` atomically: comment header, column names, one row per period."""
    dof = streams[0][1].q.shape[1]
    rows = stream_rows(streams)
    buf = io.StringIO()
    buf.write("\n".join(header_lines(header)) + "\n" + ",".join(column_names(dof)) + "\n")
    ints = rows[:, :2].astype(np.int64)
    for i, row in enumerate(rows):
        buf.write(f"{ints[i, 0]},{ints[i, 1]}," + ",".join(f"{v:.17g}" for v in row[2:]) + "\n")
    atomic_write_text(Path(path), buf.getvalue())
    return Path(path)


def write_stream_npz(path: Path, streams: Sequence[tuple[int, TimedTrajectory]], header: dict) -> Path:
    """Write ``streams`` to the .npz ``path`` atomically (columns as arrays, the header as JSON)."""
    dof = streams[0][1].q.shape[1]
    rows = stream_rows(streams)
    atomic_save_npz(Path(path), trajectory=rows[:, 0].astype(np.int64), step=rows[:, 1].astype(np.int64),
                    t=rows[:, 2], position=rows[:, 3:3 + dof], velocity=rows[:, 3 + dof:3 + 2 * dof],
                    acceleration=rows[:, 3 + 2 * dof:], header=np.array(json.dumps(header, default=json_default)))
    return Path(path)


def read_stream(path: Path) -> tuple[dict[str, np.ndarray], dict]:
    """The columns (trajectory, step, t, position, velocity, acceleration) and header of a stream CSV or .npz."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            cols = {k: np.asarray(z[k]) for k in z.files if k != "header"}
            return cols, json.loads(str(z["header"]))
    header, names, values = {}, None, []
    for line in path.read_text().splitlines():
        if line.startswith("# ") and ": " in line and names is None:
            key, value = line[2:].split(": ", 1)
            header[key] = json.loads(value)
        elif not line.startswith("#"):
            if names is None:
                names = line.split(",")
            else:
                values.append([float(v) for v in line.split(",")])
    rows = np.array(values, dtype=np.float64).reshape(-1, len(names))
    dof = (len(names) - 3) // 3
    return ({"trajectory": rows[:, 0].astype(np.int64), "step": rows[:, 1].astype(np.int64), "t": rows[:, 2],
             "position": rows[:, 3:3 + dof], "velocity": rows[:, 3 + dof:3 + 2 * dof],
             "acceleration": rows[:, 3 + 2 * dof:]}, header)
