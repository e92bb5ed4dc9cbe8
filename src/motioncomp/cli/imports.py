"""CLI command ``import``: demonstrations recorded elsewhere (LeRobot, CSV, .npz) as a motioncomp dataset."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro

from motioncomp.cli.import_flags import RecordingFlags


def import_(
    source: Annotated[Path, tyro.conf.Positional, tyro.conf.arg(metavar="SOURCE")],
    out: Path,
    format: Optional[Literal["lerobot", "csv", "npz"]] = None,
    state_key: Optional[str] = None,
    horizon: Optional[int] = None,
    resample: Literal["time", "arc"] = "time",
    recording: Annotated[RecordingFlags, tyro.conf.arg(name="")] = RecordingFlags(),
    overwrite: bool = False,
) -> None:
    """Import joint-state demonstrations as a dataset that train, plot, evaluate and fit take.

    SOURCE is a LeRobot v3.x dataset with a 7-dof joint-state column; a CSV (comma, semicolon, tab or
    whitespace separated; '#' comments and a BOM allowed; .csv.gz too) or a directory of them (one
    recording per file) with a time column and 7 joint columns, and an optional episode column (without
    one the file is one recording); or an .npz of joint trajectories (q: (N, K, 7), optional t or dt).
    With --ee, end-effector positions instead, turned into joints by the IK. Each episode is optionally
    cut into motions at rest, trimmed, checked against the FR3's joint limits (rejections are counted and
    said precisely) and resampled to L+1 states.

    Args:
        source: LeRobot dataset dir, .csv (or a directory of them) or .npz.
        out: Output dataset dir (or trajectory .npz), written atomically.
        format: lerobot, csv or npz (default: from SOURCE).
        state_key: The joint-state key (default: observation.state for LeRobot, q for .npz; ee with --ee).
        horizon: Steps L after the first state (default: the episodes' own, when they share one length).
        resample: time (equally spaced in time) or arc (equally spaced along the joint-space path).
        recording: How the recording is read, split and checked.
        overwrite: Replace an existing dataset at OUT.
    """
    from motioncomp.commands.checks import check_import
    from motioncomp.commands.outputs import hold_outputs

    hold_outputs([("--out", out)], lambda: check_import(source, out, overwrite))
    from motioncomp.export.demos import import_demonstrations

    opts = recording.options(format, state_key, horizon, resample)
    ts = import_demonstrations(source, out, opts, overwrite=overwrite)
    info = ts.meta["import"]
    for note in info["notes"]:
        print(note)
    n = info["episodes"]
    pieces = f"{info['segments']} motions from {n} recording{'s' * (n != 1)}" if "segments" in info else f"{n} episodes"
    ik = f"; {info['rejected_ik']} of {info['ee_episodes']} rejected by the IK" if opts.ee else ""
    print(f"wrote {len(ts)} of {pieces} (L={ts.horizon}, resampled by {resample}) to {out}; "
          f"{info['rejected_outside_joint_limits']} rejected for leaving the FR3's joint limits{ik}")


COMMANDS = {"import": import_}
