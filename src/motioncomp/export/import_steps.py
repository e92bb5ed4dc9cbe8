"""What ``motioncomp import`` does between reading episodes and resampling them: split, trim, check the limits.

:class:`ImportOptions` holds every choice of the command. :func:`select_pieces` takes the checked
episodes of a recording, cuts them into motions (``split``), drops leading and trailing frames
outside the FR3's range (``trim``), and rejects the pieces that still leave it (each with the joint,
value, limit and time of its first violation); the notes it returns say all of that, one line each.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from motioncomp.export.ee_tracking import EEOptions
from motioncomp.export.recording import AngleUnit, TimeUnit
from motioncomp.export.recording_limits import (Range, first_violation, fr3_range, limit_differences,
                                               panda_only_frames, trim_outside)
from motioncomp.export.segment import SplitOptions, describe_segments, split_at_rest
from motioncomp.runtime.errors import MotioncompError

Resample = Literal["time", "arc"]
Robot = Literal["fr3", "panda"]


@dataclass(frozen=True)
class ImportOptions:
    """Every choice of an import: source format and columns, units, splitting, trimming, limits, resampling,
    and for a task-space recording (``ee``) how the IK turns it into joints."""

    fmt: str | None = None
    state_key: str | None = None
    horizon: int | None = None
    how: Resample = "time"
    time_column: str | None = None
    joint_columns: str | None = None
    episode_column: str | None = None
    time_unit: TimeUnit | None = None
    units: AngleUnit = "rad"
    split: SplitOptions | None = None
    trim: bool = False
    margin: float = 0.0
    robot: Robot = "fr3"
    ee: EEOptions | None = None  # a task-space recording, turned into joints by the IK

    def table_options(self) -> dict:
        """The options a CSV reader takes."""
        return {"time_column": self.time_column, "joint_columns": self.joint_columns,
                "episode_column": self.episode_column, "time_unit": self.time_unit, "units": self.units}


@dataclass
class Piece:
    """A motion to import: where it came from (``name``), its times and joint positions."""

    name: str
    t: np.ndarray
    q: np.ndarray


@dataclass
class Selection:
    """The pieces kept, the notes to print, and the counts recorded in ``meta['import']``."""

    kept: list[Piece] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    counts: dict = field(default_factory=dict)


def _split(episodes: list[tuple[np.ndarray, np.ndarray]], opts: SplitOptions, sel: Selection) -> list[Piece]:
    opts.check()
    sel.notes.append(f"split at rest: {opts.describe()}")
    pieces, segments = [], []
    for i, (t, q) in enumerate(episodes):
        for s in split_at_rest(i, t, q, opts):
            segments.append(s)
            if s.dropped is None:
                pieces.append(Piece(f"episode {i} {s.t0:.2f}-{s.t1:.2f} s", t[s.start:s.stop], q[s.start:s.stop]))
    sel.notes += describe_segments(segments)
    sel.counts.update(segments=len(segments), dropped_segments=len(segments) - len(pieces))
    if not pieces:
        raise MotioncompError(f"--split-at-rest kept no motion: all {len(segments)} segments were dropped "
                              f"({segments[0].dropped if segments else 'no pause-free motion found'}); nothing written")
    return pieces


def _trim(pieces: list[Piece], rng: Range, sel: Selection) -> list[Piece]:
    out, total = [], 0
    for p in pieces:
        t, q, a, b = trim_outside(p.t, p.q, rng)
        if a or b:
            total += a + b
            sel.notes.append(f"trimmed {p.name}: {a} leading and {b} trailing frames outside the FR3's range")
        out.append(Piece(p.name, t, q) if len(t) >= 2 else p)  # nothing inside: rejected below, as it was
    sel.counts["trimmed_frames"] = total
    return out


def select_pieces(episodes: list[tuple[np.ndarray, np.ndarray]], opts: ImportOptions) -> Selection:
    """Split, trim and limit-check ``episodes`` (already checked by ``check_episode``) as ``opts`` says."""
    sel, rng = Selection(), fr3_range(opts.margin)
    if opts.robot == "panda":
        inside, outside = panda_only_frames(episodes)
        sel.notes.append("a Panda recording on the FR3, whose joint ranges differ: " + "; ".join(limit_differences()))
        sel.notes.append(f"{inside} frames lie inside the Panda's range but outside the FR3's; {outside} outside "
                         "even the Panda's")
    pieces = (_split(episodes, opts.split, sel) if opts.split else
              [Piece(f"episode {i}", t, q) for i, (t, q) in enumerate(episodes)])
    if opts.trim:
        pieces = _trim(pieces, rng, sel)
    rejected = []
    for p in pieces:
        why = first_violation(p.t, p.q, rng)
        if why is None:
            sel.kept.append(p)
        else:
            rejected.append((p.name, why))
            sel.notes.append(f"rejected {p.name}: {why}")
    if not sel.kept:
        hint = "" if opts.trim else "; --trim drops leading and trailing frames outside"
        which = "the only episode leaves" if len(pieces) == 1 else f"all {len(pieces)} episodes leave"
        raise MotioncompError(f"{which} the FR3's joint limits ({rejected[0][0]}: "
                              f"{rejected[0][1]}){hint}; nothing written")
    sel.counts.update(rejected_outside_joint_limits=len(rejected), rejected=[n for n, _ in rejected])
    return sel


def check_flags(split_at_rest: bool, split: SplitOptions, ee: bool, task: EEOptions) -> None:
    """One-line error for splitting or IK settings given without ``--split-at-rest`` or ``--ee``."""
    if not split_at_rest and split != SplitOptions():
        raise MotioncompError("--rest-speed, --min-pause, --min-duration and --min-travel apply with --split-at-rest only")
    if not ee and task != EEOptions():
        raise MotioncompError("--ee-columns, --ee-tolerance, --q0 and --seed apply with --ee only")
