"""CLI command ``import``: demonstrations recorded elsewhere (LeRobot, CSV, .npz) as a motioncomp dataset."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro


def import_(
    source: Annotated[Path, tyro.conf.Positional, tyro.conf.arg(metavar="SOURCE")],
    out: Path,
    format: Optional[Literal["lerobot", "csv", "npz"]] = None,
    state_key: Optional[str] = None,
    horizon: Optional[int] = None,
    resample: Literal["time", "arc"] = "time",
    time_column: Optional[str] = None,
    joint_columns: Optional[str] = None,
    episode_column: Optional[str] = None,
    time_unit: Optional[Literal["s", "ms", "us", "ns"]] = None,
    units: Literal["rad", "deg"] = "rad",
    split_at_rest: bool = False,
    rest_speed: float = 0.05,
    min_pause: float = 0.05,
    min_duration: float = 0.5,
    min_travel: float = 0.05,
    trim: bool = False,
    margin: float = 0.0,
    robot: Literal["fr3", "panda"] = "fr3",
    ee: bool = False,
    ee_columns: Optional[str] = None,
    ee_tolerance: float = 0.01,
    q0: Optional[Path] = None,
    seed: int = 0,
    overwrite: bool = False,
) -> None:
    """Import joint-state demonstrations as a dataset that train, plot, evaluate and fit take.

    SOURCE is a LeRobot v3.x dataset with a 7-dof joint-state column; a CSV (comma, semicolon, tab or
    whitespace separated; '#' comments and a BOM allowed; .csv.gz too) or a directory of them (one
    recording per file) with a time column and 7 joint columns, and an optional episode column (without
    one the file is one recording); or an .npz of joint trajectories (q: (N, K, 7), optional t or dt).
    Each episode is optionally cut into motions at rest, trimmed, checked against the FR3's joint limits
    (rejections are counted and said precisely) and resampled to L+1 states.

    Args:
        source: LeRobot dataset dir, .csv (or a directory of them) or .npz.
        out: Output dataset dir (or trajectory .npz), written atomically.
        format: lerobot, csv or npz (default: from SOURCE).
        state_key: The joint-state key (default: observation.state for LeRobot, q for .npz).
        horizon: Steps L after the first state (default: the episodes' own, when they share one length).
        resample: time (equally spaced in time) or arc (equally spaced along the joint-space path).
        time_column: CSV time column (default: t, time, timestamp, stamp, time_s/ms/ns).
        joint_columns: CSV joint columns: a regular expression ('joint_[1-7]') or a comma-separated list
            (default: joint_1..7, q1..q7, panda_joint1..7, position_0..6, or the 7 other columns).
        episode_column: CSV episode column (default: episode, episode_index or trajectory; none: one recording).
        time_unit: Unit of the CSV times (default: from the column name, else the spacing).
        units: Joint angles in rad or deg (angles beyond 2π given as rad are refused).
        split_at_rest: Cut each recording into motions at pauses.
        rest_speed: At rest: every joint slower than this [rad/s].
        min_pause: A pause lasts at least this long [s].
        min_duration: Motions shorter than this are dropped [s].
        min_travel: Motions in which no joint moves this far are dropped [rad].
        trim: Drop leading and trailing frames outside the FR3's joint limits.
        margin: Keep this distance to every joint limit [rad].
        robot: The recorded arm: fr3, or panda (its joint ranges differ; the differences are printed).
        ee: SOURCE holds end-effector positions [m] (x, y, z; optional quaternion qw, qx, qy, qz) over time
            (CSV, or .npz with ee and optional quat), turned into FR3 joints by generate's DLS IK.
        ee_columns: With --ee: the 3 position (and 4 quaternion w,x,y,z) columns, comma-separated.
        ee_tolerance: With --ee: episodes tracked worse than this anywhere are rejected [m].
        q0: With --ee: initial joint states (.npy (n, 7) or a trajectory set), one per episode or one for all
            (default: the home pose, then seeded random draws around it).
        seed: With --ee: seed of the random initial states.
        overwrite: Replace an existing dataset at OUT.
    """
    from motioncomp.commands.checks import check_import
    from motioncomp.commands.outputs import hold_outputs

    hold_outputs([("--out", out)], lambda: check_import(source, out, overwrite))
    from motioncomp.export.demos import import_demonstrations
    from motioncomp.export.ee_tracking import EEOptions
    from motioncomp.export.import_steps import ImportOptions, check_flags
    from motioncomp.export.segment import SplitOptions

    split, task = SplitOptions(rest_speed, min_pause, min_duration, min_travel), EEOptions(ee_columns, ee_tolerance,
                                                                                          q0, seed)
    check_flags(split_at_rest, split, ee, task)
    split, task = split if split_at_rest else None, task if ee else None
    opts = ImportOptions(format, state_key, horizon, resample, time_column, joint_columns, episode_column,
                         time_unit, units, split, trim, margin, robot, task)
    ts = import_demonstrations(source, out, opts, overwrite=overwrite)
    info = ts.meta["import"]
    for note in info["notes"]:
        print(note)
    n = info["episodes"]
    pieces = f"{info['segments']} motions from {n} recording{'s' * (n != 1)}" if "segments" in info else f"{n} episodes"
    ik = f"; {info['rejected_ik']} of {info['ee_episodes']} rejected by the IK" if ee else ""
    print(f"wrote {len(ts)} of {pieces} (L={ts.horizon}, resampled by {resample}) to {out}; "
          f"{info['rejected_outside_joint_limits']} rejected for leaving the FR3's joint limits{ik}")


COMMANDS = {"import": import_}
