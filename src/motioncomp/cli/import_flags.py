"""The flags of ``import`` that describe a recording: its columns and units, splitting at rest, limits, task space.

One frozen dataclass mounted in the command without a prefix (``tyro.conf.arg(name="")``), so the flags stay
``--time-column``, ``--split-at-rest``, ``--ee`` ...; :meth:`RecordingFlags.options` turns them into the
library's :class:`~motioncomp.export.import_steps.ImportOptions`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Optional


@dataclass(frozen=True)
class RecordingFlags:
    """How a recording is read (docs/export.md, "Import")."""

    time_column: Optional[str] = None
    """CSV time column (default: t, time, timestamp, stamp, time_s/ms/ns)."""
    joint_columns: Optional[str] = None
    """CSV joint columns: a regular expression ('joint_[1-7]') or a comma-separated list (default: joint_1..7,
    q1..q7, panda_joint1..7, position_0..6, or the 7 other columns)."""
    episode_column: Optional[str] = None
    """CSV episode column (default: episode, episode_index or trajectory; none: the file is one recording)."""
    time_unit: Optional[Literal["s", "ms", "us", "ns"]] = None
    """Unit of the CSV times (default: from the column name, else the spacing)."""
    units: Literal["rad", "deg"] = "rad"
    """Joint angles in rad or deg (angles beyond 2π given as rad are refused)."""
    split_at_rest: bool = False
    """Cut each recording into motions at pauses."""
    rest_speed: float = 0.05
    """With --split-at-rest: at rest means every joint slower than this [rad/s]."""
    min_pause: float = 0.05
    """With --split-at-rest: a pause lasts at least this long [s]."""
    min_duration: float = 0.5
    """With --split-at-rest: motions shorter than this are dropped [s]."""
    min_travel: float = 0.05
    """With --split-at-rest: motions in which no joint moves this far are dropped [rad]."""
    trim: bool = False
    """Drop leading and trailing frames outside the FR3's joint limits."""
    margin: float = 0.0
    """Keep this distance to every joint limit [rad]."""
    robot: Literal["fr3", "panda"] = "fr3"
    """The recorded arm: fr3, or panda (its joint ranges differ; the differences are printed)."""
    ee: bool = False
    """SOURCE holds end-effector positions [m] (x, y, z; optional quaternion qw, qx, qy, qz) over time (CSV, or
    .npz with ee and optional quat), turned into FR3 joints by generate's DLS IK."""
    ee_columns: Optional[str] = None
    """With --ee: the 3 position (and 4 quaternion w,x,y,z) columns, comma-separated."""
    ee_tolerance: float = 0.01
    """With --ee: episodes tracked worse than this anywhere are rejected [m]."""
    q0: Optional[Path] = None
    """With --ee: initial joint states (.npy (n, 7) or a trajectory set), one per episode or one for all (default:
    the home pose, then seeded random draws around it)."""
    seed: int = 0
    """With --ee: seed of the random initial states."""

    def options(self, fmt: str | None, state_key: str | None, horizon: int | None, resample: str):
        """The library's ImportOptions; one-line error for split or IK settings given without their flag."""
        from motioncomp.export.ee_tracking import EEOptions
        from motioncomp.export.import_steps import ImportOptions, check_flags
        from motioncomp.export.segment import SplitOptions

        split = SplitOptions(self.rest_speed, self.min_pause, self.min_duration, self.min_travel)
        task = EEOptions(self.ee_columns, self.ee_tolerance, self.q0, self.seed)
        check_flags(self.split_at_rest, split, self.ee, task)
        return ImportOptions(fmt, state_key, horizon, resample, self.time_column, self.joint_columns,
                             self.episode_column, self.time_unit, self.units, split if self.split_at_rest else None,
                             self.trim, self.margin, self.robot, task if self.ee else None)
