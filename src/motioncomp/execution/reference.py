"""The commanded joint stream: a time-optimal timing of a path, made jerk-limited for a 1 kHz controller.

toppra's timing (``motioncomp.robot.timing.optimal_timing``) has piecewise-constant path
acceleration, so its joint accelerations jump: measured on reach+x demonstrations, a peak jerk of
2·10⁴ to 3·10⁴ rad/s³ in the 1 kHz stream, where the FR3 allows 5000. ``jerk_limited`` averages the
stream over a window of n control periods: an average of samples within the velocity, acceleration
and joint limits stays within them, and each acceleration step becomes (q̈[i] − q̈[i−n]) / n, so a
window n ≥ range(q̈) / (jerk · dt) bounds the finite-difference jerk by ``jerk``. The motion is then
n − 1 periods (a few ms) longer, and leaves the path by O(n²dt²·q̈), micro-radians.
"""

from __future__ import annotations

import numpy as np

from motioncomp.robot.limits import LIMIT_TOLERANCE, JointLimits
from motioncomp.robot.timing import TimedTrajectory, Timing, TimingTooLong, optimal_timing
from motioncomp.runtime.errors import MotioncompError

RETIMINGS = 4  # slower timings tried when a stream overshoots the limits between toppra's grid points
RETIME_SLACK = 1e-4  # each retiming aims this far (relative) below the limits
FAILURE_SLOWDOWN = 0.01  # where toppra finds no timing, it is asked once more at a speed this much lower


def jerk_window(qdd: np.ndarray, jerk: np.ndarray, dt: float) -> int:
    """Smallest moving-average length n that bounds the jerk of a stream from rest to rest by ``jerk``."""
    span = np.maximum(qdd.max(axis=0), 0.0) - np.minimum(qdd.min(axis=0), 0.0)  # rest (q̈ = 0) on both ends
    return max(1, int(np.ceil((span / (np.asarray(jerk) * dt)).max() - 1e-9)))


def _moving_average(x: np.ndarray, n: int, before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Length-n moving average of x (K, dof) padded with ``before``/``after``: (K + n − 1, dof)."""
    padded = np.concatenate([np.repeat(before[None], n - 1, 0), x, np.repeat(after[None], n - 1, 0)])
    c = np.cumsum(np.concatenate([np.zeros((1, x.shape[1])), padded]), axis=0)
    return (c[n:] - c[:-n]) / n


def jerk_limited(traj: TimedTrajectory, jerk: np.ndarray, dt: float) -> TimedTrajectory:
    """``traj``, sampled every ``dt`` from rest to rest, averaged over the window ``jerk_window`` picks."""
    n = jerk_window(traj.qdd, jerk, dt)
    if n == 1:
        return traj
    zero = np.zeros(traj.q.shape[1])
    q = _moving_average(traj.q, n, traj.q[0], traj.q[-1])
    qd = _moving_average(traj.qd, n, zero, zero)
    qdd = _moving_average(traj.qdd, n, zero, zero)
    return TimedTrajectory(np.arange(len(q)) * dt, q, qd, qdd)


def overshoot(s: TimedTrajectory, limits: JointLimits, dt: float) -> tuple[float, float]:
    """The stream's peak velocity and acceleration over ``limits`` (ratios; <= 1 within them), each the larger of
    the stream's own values and its finite differences every ``dt``."""
    v = max((np.abs(np.diff(s.q, axis=0)) / dt / limits.velocity).max(initial=0.0),
            (np.abs(s.qd) / limits.velocity).max(initial=0.0))
    a = max((np.abs(np.diff(s.qd, axis=0)) / dt / limits.acceleration).max(initial=0.0),
            (np.abs(s.qdd) / limits.acceleration).max(initial=0.0))
    return float(v), float(a)


def _timing_or_slower(path: np.ndarray, limits: JointLimits, speed: float, max_duration: float | None) -> Timing:
    """:func:`optimal_timing` under ``limits.scaled(speed)``; where toppra finds no timing (its LP failed on every
    grid and knot choice), once more at a speed :data:`FAILURE_SLOWDOWN` lower before the path is called untimeable."""
    try:
        return optimal_timing(path, limits.scaled(speed), max_duration=max_duration)
    except TimingTooLong:
        raise
    except MotioncompError as first:
        try:
            return optimal_timing(path, limits.scaled(speed * (1 - FAILURE_SLOWDOWN)), max_duration=max_duration)
        except MotioncompError:
            raise first from None


def reference(path: np.ndarray, limits: JointLimits, speed: float = 1.0, dt: float = 1e-3,
              limit_jerk: bool = True, max_duration: float | None = None) -> tuple[TimedTrajectory, float]:
    """The command stream for ``path`` (L+1, dof) at ``speed`` × the limits, and toppra's own peak jerk.

    Time-optimal under ``limits.scaled(speed)`` (velocity × s, acceleration × s²), then, with
    ``limit_jerk``, jerk-limited to the scaled jerk limit (× s³). toppra keeps the limits at its grid points
    only, so a stream that still overshoots them between (by parts per million, or more on a zigzag) is slowed
    a little (the same timing run slower, :meth:`Timing.sample`), up to :data:`RETIMINGS` times, until it keeps
    them within ``LIMIT_TOLERANCE``; a path toppra cannot time is tried once more a little slower
    (:func:`_timing_or_slower`). The second value is the peak jerk [rad/s³] of the timing before the jerk
    limiting, for the record. ``max_duration`` is :func:`~motioncomp.robot.timing.optimal_timing`'s.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise MotioncompError(f"the control period must be positive, got {dt}")
    scaled, factor = limits.scaled(speed), 1.0
    timing = _timing_or_slower(path, limits, speed, max_duration)
    for _ in range(RETIMINGS + 1):
        if max_duration is not None and timing.duration / factor > max_duration:
            raise TimingTooLong(timing.duration / factor, max_duration, timed=True)
        timed = timing.sample(dt, factor)
        stream = jerk_limited(timed, scaled.jerk, dt) if limit_jerk else timed
        v, a = overshoot(stream, scaled, dt)
        worst = max(v, np.sqrt(a))  # the speed factor that brings both back: velocity ∝ s, acceleration ∝ s²
        if worst <= 1 + LIMIT_TOLERANCE:
            break
        factor *= (1 - RETIME_SLACK) / worst
    return stream, float(stream_jerk(timed.qdd, dt).max())


def stream_jerk(qdd: np.ndarray, dt: float) -> np.ndarray:
    """Peak |Δq̈| / dt per joint of an acceleration stream (K, dof) that starts and ends at rest."""
    zero = np.zeros((1, qdd.shape[1]))
    return np.abs(np.diff(np.concatenate([zero, qdd, zero]), axis=0)).max(axis=0) / dt
