"""Per-trajectory smoothness and executability: jerk, time-optimal duration, joint-limit violations.

Trajectories are fixed-step joint paths ``q`` (N, L+1, dof), q0 first. Jerk is measured per
control step, without the period: the third difference ``Δ³q[t] = q[t+3] - 3q[t+2] + 3q[t+1] - q[t]``
(rad per step³; divide by dt³ for rad/s³). A trajectory's jerk is the mean of ``|Δ³q|`` over its
L-2 steps and its joints, its peak jerk the largest ``|Δ³q|`` over both. For a path sampled from a
polynomial in time with step h, a quadratic gives 0 and a cubic ``a t³`` gives ``6 a h³`` at every
step and joint.

The time-optimal duration is the fastest rest-to-rest timing of the path under the robot's
velocity and acceleration limits (:func:`motioncomp.robot.timing.time_optimal_duration`, toppra).
"""

from __future__ import annotations

import logging
from contextlib import contextmanager

import numpy as np

from motioncomp.robot.limits import JointLimits, fr3_limits
from motioncomp.robot.timing import GRID_POINTS, time_optimal_duration
from motioncomp.runtime.errors import MotioncompError

# toppra's reachability step occasionally fails on a fine grid where a path comes to rest; a
# coarser grid then succeeds (about 1% longer at 200 points than at 1000 on reach demonstrations)
FALLBACK_GRIDS = (GRID_POINTS, 400, 200, 100)


def joint_paths(q, dof: int | None = None, min_states: int = 2) -> np.ndarray:
    """``q`` as a float64 (N, L+1, dof) array with at least ``min_states`` states, finite; else one-line errors."""
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 3 or q.shape[0] < 1:
        raise MotioncompError(f"joint trajectories must have shape (N >= 1, L+1, dof), got {q.shape}")
    if dof is not None and q.shape[2] != dof:
        raise MotioncompError(f"joint trajectories must have {dof} joints per state, got shape {q.shape}")
    if q.shape[1] < min_states:
        raise MotioncompError(f"need at least {min_states} states per trajectory, got {q.shape[1]}")
    if not np.isfinite(q).all():
        raise MotioncompError("joint trajectories contain NaN or inf")
    return q


def third_difference(q) -> np.ndarray:
    """``|Δ³q|`` per step and joint, (N, L-2, dof), in rad per step³."""
    return np.abs(np.diff(joint_paths(q, min_states=4), n=3, axis=1))


def trajectory_jerk(q) -> np.ndarray:
    """Jerk of each trajectory, (N,): the mean of ``|Δ³q|`` over its steps and joints [rad/step³]."""
    return third_difference(q).mean(axis=(1, 2))


def trajectory_peak_jerk(q) -> np.ndarray:
    """Peak jerk of each trajectory, (N,): the largest ``|Δ³q|`` over its steps and joints [rad/step³]."""
    return third_difference(q).max(axis=(1, 2))


@contextmanager
def _quiet_toppra():
    """Silence toppra's per-grid-point warnings of a failed attempt (the fallback grids handle it)."""
    previous = logging.root.manager.disable
    logging.disable(logging.WARNING)
    try:
        yield
    finally:
        logging.disable(previous)


def _duration(path: np.ndarray, limits: JointLimits) -> float:
    for grid in FALLBACK_GRIDS:
        try:
            return time_optimal_duration(path, limits, grid_points=grid)
        except MotioncompError:
            continue
    return float("nan")


def time_optimal_durations(q, limits: JointLimits | None = None, max_paths: int | None = None) -> np.ndarray:
    """Time-optimal rest-to-rest duration [s] of each of the first ``max_paths`` trajectories (all when None).

    Limits default to the FR3's (:func:`motioncomp.robot.limits.fr3_limits`). A path toppra cannot
    time on any of ``FALLBACK_GRIDS`` gives NaN. Cost: one toppra solve per path, about 40 ms of
    CPU for 65 states on the default grid (docs/history/benchmarks-log.md), plus toppra's import (under a second)
    once; hence the subsets of 20 paths in :func:`motioncomp.metrics.summary.smoothness_summary`.
    """
    limits = fr3_limits() if limits is None else limits
    q = joint_paths(q, dof=limits.dof)
    if max_paths is not None:
        if max_paths < 1:
            raise MotioncompError(f"max_paths must be at least 1, got {max_paths}")
        q = q[:max_paths]
    with _quiet_toppra():
        return np.array([_duration(path, limits) for path in q])


def joint_limit_violations(q, limits: JointLimits | None = None) -> dict:
    """How many trajectories leave the joint ranges, and by how much.

    Returns ``dict(outside, fraction, worst_rad, min_margin_rad)``: the count and fraction of
    trajectories with any state outside ``[lower, upper]``, the largest violation in radians (0
    when none) and the smallest margin to a limit over the whole set (< 0 when outside).
    """
    limits = fr3_limits() if limits is None else limits
    q = joint_paths(q, dof=limits.dof)
    margin = limits.margin(q).min(axis=1)  # (N,)
    outside = margin < 0
    return dict(outside=int(outside.sum()), fraction=float(outside.mean()),
                worst_rad=float(max(0.0, -margin.min())), min_margin_rad=float(margin.min()))
