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
    overwrite: bool = False,
) -> None:
    """Import joint-state demonstrations as a dataset that train, plot, evaluate and fit take.

    SOURCE is a LeRobot v3.0 dataset with a 7-dof joint-state column, a CSV of timestamped joint
    positions (columns: episode, t, then the 7 joints in rad), or an .npz of joint trajectories
    (q: (N, K, 7), optional t or dt). Each episode is resampled to L+1 states, by time or by
    joint-space arc length; episodes that leave the FR3's joint limits are rejected and counted.

    Args:
        source: LeRobot dataset dir, .csv or .npz.
        out: Output dataset dir (or trajectory .npz), written atomically.
        format: lerobot, csv or npz (default: from SOURCE).
        state_key: The joint-state key (default: observation.state for LeRobot, q for .npz).
        horizon: Steps L after the first state (default: the episodes' own, when they share one length).
        resample: time (equally spaced in time) or arc (equally spaced along the joint-space path).
        overwrite: Replace an existing dataset at OUT.
    """
    from motioncomp.commands.checks import check_import
    from motioncomp.commands.outputs import hold_outputs

    hold_outputs([("--out", out)], lambda: check_import(source, out, overwrite))
    from motioncomp.export.demos import import_demonstrations

    ts = import_demonstrations(source, out, fmt=format, state_key=state_key, horizon=horizon, how=resample,
                               overwrite=overwrite)
    info = ts.meta["import"]
    print(f"wrote {len(ts)} of {info['episodes']} episodes (L={ts.horizon}, resampled by {resample}) to {out}; "
          f"{info['rejected_outside_joint_limits']} rejected for leaving the FR3's joint limits")


COMMANDS = {"import": import_}
