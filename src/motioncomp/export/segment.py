"""Cut a continuous recording into its motions at the pauses between them (``import --split-at-rest``).

The arm is at rest over a frame interval when every joint's speed, |Δq_j| / Δt, is below
``rest_speed``; a pause is a run of such intervals lasting at least ``min_pause`` seconds. The
motions are what lies between pauses, each from the last frame of one pause to the first frame of
the next (so it starts and ends at rest); the rest before the first motion and after the last is
left out. A motion shorter than ``min_duration`` or whose joints travel less than ``min_travel``
(the largest range over one joint) is dropped. Every segment, kept or dropped, is reported with its
times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motioncomp.runtime.errors import MotioncompError


@dataclass(frozen=True)
class SplitOptions:
    """When the arm counts as at rest, and which motions are kept (units: rad/s, s, rad)."""

    rest_speed: float = 0.05  # rad/s, every joint
    min_pause: float = 0.05  # s
    min_duration: float = 0.5  # s
    min_travel: float = 0.05  # rad, the largest range of one joint over the motion

    def check(self) -> None:
        """One-line error for a threshold that is not a finite positive number."""
        for name, value in vars(self).items():
            if not (np.isfinite(value) and value > 0):
                raise MotioncompError(f"--{name.replace('_', '-')} must be a positive number, got {value}")

    def describe(self) -> str:
        """The settings, as the import prints them."""
        return (f"at rest: every joint below {self.rest_speed:g} rad/s for at least {self.min_pause:g} s "
                f"(--rest-speed, --min-pause); kept: motions of at least {self.min_duration:g} s moving some "
                f"joint at least {self.min_travel:g} rad (--min-duration, --min-travel)")


@dataclass(frozen=True)
class Segment:
    """Frames ``start``..``stop`` - 1 of an episode, from ``t0`` to ``t1`` s, and why it was dropped (None: kept)."""

    episode: int
    start: int
    stop: int
    t0: float
    t1: float
    dropped: str | None = None


def pauses(t: np.ndarray, q: np.ndarray, opts: SplitOptions) -> list[tuple[int, int]]:
    """The pauses of one recording as (first frame, last frame) pairs, in order."""
    dt = np.diff(t)
    rest = (np.abs(np.diff(q, axis=0)) < opts.rest_speed * dt[:, None]).all(axis=1)  # (K-1,) intervals
    out, i = [], 0
    while i < len(rest):
        if not rest[i]:
            i += 1
            continue
        j = i
        while j < len(rest) and rest[j]:
            j += 1
        if t[j] - t[i] >= opts.min_pause - 1e-12:
            out.append((i, j))  # intervals i..j-1 at rest: frames i..j
        i = j
    return out


def split_at_rest(index: int, t: np.ndarray, q: np.ndarray, opts: SplitOptions) -> list[Segment]:
    """The motions of episode ``index`` between its pauses, each kept or dropped with the reason."""
    marks = pauses(t, q, opts)
    if len(marks) == 1 and marks[0] == (0, len(t) - 1):
        raise MotioncompError(f"episode {index} is at rest throughout ({t[-1] - t[0]:.3f} s with every joint below "
                              f"{opts.rest_speed:g} rad/s): nothing to import")
    bounds = [0] + [k for a, b in marks for k in (a, b)] + [len(t) - 1]
    segments = []
    for a, b in zip(bounds[0::2], bounds[1::2]):
        if b <= a:
            continue  # a pause at the very start or end
        travel = float(np.ptp(q[a:b + 1], axis=0).max())
        why = (f"shorter than {opts.min_duration:g} s" if t[b] - t[a] < opts.min_duration else
               f"moves only {travel:.3f} rad" if travel < opts.min_travel else None)
        segments.append(Segment(index, a, b + 1, float(t[a]), float(t[b]), why))
    return segments


def describe_segments(segments: list[Segment]) -> list[str]:
    """One line per segment: its episode, times, frames and whether it was kept."""
    return [f"episode {s.episode} {s.t0:.2f}-{s.t1:.2f} s ({s.stop - s.start} frames): "
            f"{'kept' if s.dropped is None else 'dropped, ' + s.dropped}" for s in segments]
