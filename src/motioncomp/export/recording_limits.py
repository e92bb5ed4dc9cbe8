"""Joint limits of imported recordings, said precisely: the first violation, trimming, a margin, Panda vs FR3.

A recording of a Franka Panda lands on the FR3, whose joint ranges differ (joint 4's upper limit is
-0.0698 rad on the Panda and -0.1518 rad on the FR3; joint 6's lower 0.0175 rad below zero against
0.5445 rad above). :func:`limit_differences` names them; :func:`first_violation` says where an
episode first leaves the FR3's range (joint, value, limit, time) and :func:`trim_outside` drops the
leading and trailing frames outside it (a recording that starts at the Panda's all-zero pose).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motioncomp.robot.limits import fr3_limits
from motioncomp.runtime.errors import MotioncompError

# Franka Emika Panda joint position limits [rad] (Franka's Panda datasheet / franka_description).
PANDA_LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
PANDA_UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])


@dataclass(frozen=True)
class Range:
    """Joint position limits shrunk by a margin [rad]."""

    lower: np.ndarray
    upper: np.ndarray
    margin: float = 0.0

    def inside(self, q: np.ndarray) -> np.ndarray:
        """Whether each frame of ``q`` (K, dof) lies within every joint's range."""
        return ((q >= self.lower) & (q <= self.upper)).all(axis=1)


def fr3_range(margin: float = 0.0) -> Range:
    """The FR3's joint range kept ``margin`` rad clear of every limit; one-line error for a bad margin."""
    lim = fr3_limits()
    if not (np.isfinite(margin) and 0 <= margin < (lim.upper - lim.lower).min() / 2):
        raise MotioncompError(f"--margin must be between 0 and {(lim.upper - lim.lower).min() / 2:.3f} rad, got {margin}")
    return Range(lim.lower + margin, lim.upper - margin, margin)


def first_violation(t: np.ndarray, q: np.ndarray, rng: Range) -> str | None:
    """Where ``q`` first leaves ``rng``: joint, value, limit, time and how many frames are outside; None if never."""
    outside = ~rng.inside(q)
    if not outside.any():
        return None
    k = int(np.flatnonzero(outside)[0])
    low, high = q[k] < rng.lower, q[k] > rng.upper
    j = int(np.flatnonzero(low | high)[0])
    side, limit = ("below", rng.lower[j]) if low[j] else ("above", rng.upper[j])
    margin = f" (limit less the {rng.margin:g} rad margin)" if rng.margin else ""
    return (f"joint {j + 1} = {q[k, j]:.4f} rad at t = {t[k]:.3f} s is {side} the FR3's {limit:.4f}{margin}; "
            f"{int(outside.sum())} of {len(q)} frames outside")


def trim_outside(t: np.ndarray, q: np.ndarray, rng: Range) -> tuple[np.ndarray, np.ndarray, int, int]:
    """``t`` and ``q`` without their leading and trailing frames outside ``rng``, and how many of each went."""
    inside = np.flatnonzero(rng.inside(q))
    if not len(inside):
        return t[:0], q[:0], len(q), 0
    a, b = int(inside[0]), int(inside[-1]) + 1
    return t[a:b], q[a:b], a, len(q) - b


def limit_differences() -> list[str]:
    """How the Panda's joint ranges differ from the FR3's, joint by joint (rad)."""
    lim = fr3_limits()
    out = []
    for j in range(len(PANDA_LOWER)):
        if not (np.isclose(PANDA_LOWER[j], lim.lower[j]) and np.isclose(PANDA_UPPER[j], lim.upper[j])):
            out.append(f"joint {j + 1}: Panda [{PANDA_LOWER[j]:.4f}, {PANDA_UPPER[j]:.4f}], "
                       f"FR3 [{lim.lower[j]:.4f}, {lim.upper[j]:.4f}]")
    return out


def panda_only_frames(episodes: list[tuple[np.ndarray, np.ndarray]]) -> tuple[int, int]:
    """(frames inside the Panda's range but outside the FR3's, frames outside even the Panda's) of ``episodes``."""
    fr3, panda = fr3_range(), Range(PANDA_LOWER, PANDA_UPPER)
    both = [(panda.inside(q), fr3.inside(q)) for _, q in episodes]
    return int(sum((p & ~f).sum() for p, f in both)), int(sum((~p).sum() for p, _ in both))
