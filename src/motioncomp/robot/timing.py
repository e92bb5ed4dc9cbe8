"""Time-optimal time-parameterisation of a joint path under velocity and acceleration limits (toppra).

A path is the sequence of configurations of one trajectory, (L+1, dof), taken as waypoints of a
cubic spline over a uniform path parameter s in [0, 1]. TOPP-RA (Pham and Pham, 2018) finds the
fastest rest-to-rest timing s(t) that keeps every joint within its velocity and acceleration
limits; the result is sampled at a fixed control period for execution.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from motioncomp.robot.limits import JointLimits
from motioncomp.runtime.errors import MotioncompError

GRID_POINTS = 1000  # toppra's grid on s; limits hold only at grid points, so a coarse grid overshoots between them
# (knots, grid points) tried in order when toppra's LP fails on uniform knots and GRID_POINTS (see _knots)
RETRIES = (("uniform", 2 * GRID_POINTS), ("chord", GRID_POINTS), ("chord", 2 * GRID_POINTS))


@dataclass(frozen=True)
class TimedTrajectory:
    """A joint trajectory sampled in time: t (K,), q, qd, qdd (K, dof); ``duration`` = t[-1]."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    @property
    def duration(self) -> float:
        """Length in seconds."""
        return float(self.t[-1])

    def peak_jerk(self) -> np.ndarray:
        """Largest |d³q/dt³| per joint [rad/s³], by finite differences of qdd; zeros for under 2 samples."""
        if len(self.t) < 2:
            return np.zeros(self.q.shape[1])
        return np.abs(np.diff(self.qdd, axis=0) / np.diff(self.t)[:, None]).max(axis=0)


class TimingTooLong(MotioncompError):
    """A timing over the cap asked for; ``duration`` is its length, or a lower bound when ``timed`` is False."""

    def __init__(self, duration: float, cap: float, timed: bool):
        self.duration, self.cap, self.timed = float(duration), float(cap), timed
        what = f"{duration:.3g} s" if timed else f"at least {duration:.3g} s"
        super().__init__(f"{what} > {cap:g} s (not {'simulated' if timed else 'timed'})")


def duration_lower_bound(path: np.ndarray, limits: JointLimits) -> float:
    """A lower bound [s] on any timing of ``path`` (L+1, dof): each joint's travel over its velocity limit.

    The spline passes through every waypoint, so joint j travels at least the waypoints' total
    variation; cheap, and what keeps a path of absurd values from being sampled at all.
    """
    travel = np.abs(np.diff(np.asarray(path, dtype=np.float64), axis=0)).sum(axis=0)
    with np.errstate(over="ignore"):
        return float((travel / limits.velocity).max())


def _check_path(path: np.ndarray, limits: JointLimits) -> np.ndarray:
    path = np.asarray(path, dtype=np.float64)
    if path.ndim != 2 or path.shape[1] != limits.dof or path.shape[0] < 2:
        raise MotioncompError(f"a joint path must have shape (L+1 >= 2, {limits.dof}), got {path.shape}")
    if not np.all(np.isfinite(path)):
        raise MotioncompError("a joint path contains NaN or infinite values")
    return path


def _quiet_toppra() -> None:
    """Keep toppra's log (a warning per failed LP step, repeated per handler) off the terminal: a failure becomes
    this module's one-line error instead."""
    logger = logging.getLogger("toppra")
    logger.setLevel(logging.CRITICAL)
    logger.propagate = False
    if not logger.handlers:
        logger.addHandler(logging.NullHandler())


def _knots(path: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """The spline's path parameter at each waypoint and the waypoints: ``uniform`` on [0, 1], or ``chord``, the
    cumulative joint-space distance (repeated waypoints dropped), which keeps toppra's LP well conditioned where the
    path rests, steps or barely moves (there a uniform parameter's tiny or zero path speed defeats it)."""
    if kind == "uniform":
        return np.linspace(0.0, 1.0, len(path)), path
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-9 * seg.sum()])
    return np.concatenate([[0.0], np.cumsum(seg[keep[1:]])]), path[keep]


def _toppra(path: np.ndarray, limits: JointLimits, grid_points: int):
    """toppra's timing of ``path``: on ``grid_points`` with uniform knots (:func:`_knots`), and where its LP fails
    numerically there (it does on some paths that other settings time), with each of :data:`RETRIES`."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    _quiet_toppra()
    constraints = [constraint.JointVelocityConstraint(limits.velocity),
                   constraint.JointAccelerationConstraint(limits.acceleration)]
    for kind, n in dict.fromkeys((("uniform", grid_points), *RETRIES)):
        spline = toppra.SplineInterpolator(*_knots(path, kind))
        instance = algo.TOPPRA(constraints, spline, parametrizer="ParametrizeConstAccel", gridpt_min_nb_points=n)
        traj = instance.compute_trajectory()
        if traj is not None:
            return traj
    raise MotioncompError("toppra found no feasible timing for the path under the given limits")


@dataclass(frozen=True)
class Timing:
    """toppra's fastest timing of one path, not yet sampled: ``at(t)`` gives the path's state at time t (None for a
    path that does not move, which stays at ``rest``) and ``duration`` its length in seconds."""

    at: object | None  # toppra's trajectory: at(t), at(t, 1), at(t, 2) are q, qd, qdd
    rest: np.ndarray
    duration: float

    def sample(self, dt: float, rate: float = 1.0) -> TimedTrajectory:
        """The timing sampled every ``dt`` seconds, run at ``rate`` times its speed.

        ``rate`` k < 1 gives the fastest timing under the limits scaled by k (velocity) and k² (acceleration):
        toppra's problem in (ṡ², s̈) scales by k², so the optimal s(t) becomes s(k t), with no new solve."""
        if self.at is None:
            zero = np.zeros((1, len(self.rest)))
            return TimedTrajectory(np.zeros(1), self.rest[None].copy(), zero, zero.copy())
        duration = self.duration / rate
        n = int(np.ceil(duration / dt)) + 1
        t = np.minimum(np.arange(n) * dt, duration)
        s = np.minimum(t * rate, self.duration)
        return TimedTrajectory(t, self.at(s), rate * self.at(s, 1), rate**2 * self.at(s, 2))


def optimal_timing(path: np.ndarray, limits: JointLimits, grid_points: int = GRID_POINTS,
                   max_duration: float | None = None) -> Timing:
    """The fastest rest-to-rest :class:`Timing` of ``path`` (L+1, dof) under ``limits``.

    With ``max_duration``, a path whose timing would last longer raises :class:`TimingTooLong` (before toppra
    runs when :func:`duration_lower_bound` already exceeds it)."""
    path = _check_path(path, limits)
    if np.abs(path - path[0]).max() < 1e-12:
        return Timing(None, path[0].copy(), 0.0)
    if max_duration is not None and (bound := duration_lower_bound(path, limits)) > max_duration:
        raise TimingTooLong(bound, max_duration, timed=False)
    traj = _toppra(path, limits, grid_points)
    if max_duration is not None and traj.duration > max_duration:
        raise TimingTooLong(traj.duration, max_duration, timed=True)
    return Timing(traj, path[0].copy(), float(traj.duration))


def time_optimal(path: np.ndarray, limits: JointLimits, dt: float = 1e-3,
                 grid_points: int = GRID_POINTS, max_duration: float | None = None) -> TimedTrajectory:
    """The fastest rest-to-rest timing of ``path`` (L+1, dof) under ``limits``, sampled every ``dt`` seconds.

    A path that does not move gives a single-sample trajectory of duration 0. ``max_duration`` is
    :func:`optimal_timing`'s.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise MotioncompError(f"the sampling period dt must be positive, got {dt}")
    return optimal_timing(path, limits, grid_points, max_duration).sample(dt)


def time_optimal_duration(path: np.ndarray, limits: JointLimits, grid_points: int = GRID_POINTS) -> float:
    """Duration [s] of the fastest rest-to-rest timing of ``path`` under ``limits`` (0 for a path that does not move)."""
    path = _check_path(path, limits)
    if np.abs(path - path[0]).max() < 1e-12:
        return 0.0
    return float(_toppra(path, limits, grid_points).duration)


def bang_bang_time(distance: float, v_max: float, a_max: float) -> float:
    """Closed-form fastest rest-to-rest time of one joint over ``distance``: d/v + v/a if d >= v²/a, else 2√(d/a)."""
    d = abs(float(distance))
    if d >= v_max**2 / a_max:
        return d / v_max + v_max / a_max
    return 2.0 * float(np.sqrt(d / a_max))
