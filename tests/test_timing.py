"""Time-parameterisation against closed-form answers, and the FR3 limits."""

import numpy as np
import pytest

from motioncomp.robot.limits import FR3_VELOCITY, JointLimits, fr3_limits
from motioncomp.robot.timing import bang_bang_time, optimal_timing, time_optimal, time_optimal_duration
from motioncomp.runtime.errors import MotioncompError


def one_joint(v: float, a: float) -> JointLimits:
    one = np.ones(1)
    return JointLimits(-10 * one, 10 * one, v * one, a * one, 5000 * one, 87 * one)


@pytest.mark.parametrize("d", [2.0, 0.3, 0.05])  # above and below the triangular/trapezoidal switch v²/a
def test_single_joint_matches_bang_bang(d):
    lim = one_joint(2.62, 10.0)
    path = np.linspace(0.0, d, 65)[:, None]
    expected = bang_bang_time(d, 2.62, 10.0)
    assert time_optimal_duration(path, lim) == pytest.approx(expected, rel=0.02)


def test_bang_bang_closed_form():
    assert bang_bang_time(2.0, 2.0, 4.0) == pytest.approx(2.0 / 2.0 + 2.0 / 4.0)  # trapezoid
    assert bang_bang_time(0.25, 2.0, 4.0) == pytest.approx(0.5)  # triangle: 2·sqrt(0.25/4)


def test_timed_trajectory_respects_limits_and_ends():
    lim = fr3_limits()
    rng = np.random.default_rng(0)
    q0 = (lim.lower + lim.upper) / 2
    path = q0 + np.cumsum(rng.normal(0, 0.01, (65, 7)), axis=0)
    timed = time_optimal(path, lim, dt=1e-3)
    assert np.allclose(timed.q[0], path[0], atol=1e-9) and np.allclose(timed.q[-1], path[-1], atol=1e-6)
    assert np.all(np.abs(timed.qd) <= lim.velocity * 1.01)
    assert np.all(np.abs(timed.qdd) <= lim.acceleration * 1.02)
    assert timed.duration == pytest.approx(time_optimal_duration(path, lim), abs=1e-3)


def test_speed_scales_duration():
    lim = fr3_limits()
    path = np.linspace(0.0, 0.5, 65)[:, None] * np.ones(7) + (lim.lower + lim.upper) / 2
    t1 = time_optimal_duration(path, lim)
    assert time_optimal_duration(path, lim.scaled(0.5)) == pytest.approx(2 * t1, rel=0.01)


def test_a_timing_run_slower_is_toppras_timing_under_the_scaled_limits():
    """Timing.sample(rate=k) reuses one solve for the limits scaled by k (velocity) and k² (acceleration): the same
    duration / k and the same states as toppra solved again under them, and within those limits."""
    lim, k = fr3_limits(), 0.8
    rng = np.random.default_rng(1)
    path = (lim.lower + lim.upper) / 2 + np.cumsum(rng.normal(0, 0.02, (33, 7)), axis=0)
    timing = optimal_timing(path, lim)
    slow, again = timing.sample(1e-3, k), time_optimal(path, lim.scaled(k), dt=1e-3)
    assert slow.duration == pytest.approx(timing.duration / k, rel=1e-9)
    assert slow.duration == pytest.approx(again.duration, rel=1e-6)
    n = min(len(slow.t), len(again.t))
    assert np.abs(slow.q[:n] - again.q[:n]).max() < 1e-5
    assert np.all(np.abs(slow.qd) <= k * lim.velocity * (1 + 1e-3))
    assert np.all(np.abs(slow.qdd) <= k**2 * lim.acceleration * (1 + 1e-2))
    assert np.allclose(slow.q[[0, -1]], path[[0, -1]], atol=1e-6)


def test_still_path_and_bad_input():
    lim = fr3_limits()
    still = np.zeros((10, 7))
    assert time_optimal_duration(still, lim) == 0.0
    assert time_optimal(still, lim).duration == 0.0
    with pytest.raises(MotioncompError, match="NaN"):
        time_optimal_duration(np.full((5, 7), np.nan), lim)
    with pytest.raises(MotioncompError, match="shape"):
        time_optimal_duration(np.zeros((5, 6)), lim)
    with pytest.raises(MotioncompError, match="speed"):
        lim.scaled(0.0)


def test_fr3_limits():
    lim = fr3_limits()
    assert lim.dof == 7 and tuple(lim.velocity) == FR3_VELOCITY
    assert np.all(lim.lower < lim.upper) and np.all(lim.torque[:4] == 87.0) and np.all(lim.torque[4:] == 12.0)
    assert lim.margin((lim.lower + lim.upper) / 2) > 0 and lim.margin(lim.upper + 0.1) == pytest.approx(-0.1)
