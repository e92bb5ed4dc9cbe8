"""Smoothness measures against analytic answers: jerk of polynomials, bang-bang durations, known end offsets."""

import json

import numpy as np
import pytest

from motioncomp.metrics import (joint_limit_violations, reach_axis, reach_endpoint_error, smoothness_summary,
                                time_optimal_durations, trajectory_jerk, trajectory_peak_jerk)
from motioncomp.metrics.summary import format_smoothness
from motioncomp.robot.limits import fr3_limits
from motioncomp.robot.timing import bang_bang_time
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet

H = 0.05  # step


def polynomial_paths(a: np.ndarray, b: float = 0.3, states: int = 65) -> np.ndarray:
    """One trajectory per row of ``a`` (N, 7): q_j(t) = a_j t³ + b t² + mid-range, t = k·H."""
    lim = fr3_limits()
    t = np.arange(states)[None, :, None] * H
    return (lim.lower + lim.upper) / 2 + a[:, None, :] * t**3 + b * t**2


def test_cubic_has_constant_third_difference_and_quadratic_none():
    a = np.array([[0.1, -0.2, 0.05, 0.0, 0.3, -0.1, 0.2], [0.0] * 7])
    q = polynomial_paths(a)
    expected = 6 * np.abs(a) * H**3  # per joint, at every step
    assert trajectory_jerk(q) == pytest.approx(expected.mean(axis=1), rel=1e-6, abs=1e-12)
    assert trajectory_peak_jerk(q) == pytest.approx(expected.max(axis=1), rel=1e-6, abs=1e-12)
    assert trajectory_jerk(q)[1] < 1e-12  # the second row is a pure quadratic


def test_jerk_sees_one_chattering_joint():
    q = polynomial_paths(np.zeros((1, 7)), b=0.0)
    q[0, -6:, 3] += 0.05 * (-1) ** np.arange(6)  # joint 4 alternating by 0.1 rad, as IK chatter does
    assert trajectory_peak_jerk(q)[0] == pytest.approx(0.4)  # |Δ³| of ±0.05 alternation = 8 · 0.05
    with pytest.raises(MotioncompError, match="at least 4 states"):
        trajectory_jerk(q[:, :3])
    with pytest.raises(MotioncompError, match="NaN"):
        trajectory_jerk(np.full((1, 5, 7), np.nan))


@pytest.mark.parametrize("joint, d", [(1, 1.0), (4, 0.2)])  # trapezoid (d >= v²/a) and triangle
def test_durations_match_bang_bang_for_one_joint_in_seven(joint, d):
    lim = fr3_limits()
    q = np.repeat(((lim.lower + lim.upper) / 2)[None, None], 3, axis=0).repeat(65, axis=1)
    q[:, :, joint] += np.linspace(0.0, d, 65)[None] * np.array([1.0, -1.0, 0.5])[:, None]
    dur = time_optimal_durations(q, lim, max_paths=2)
    assert dur.shape == (2,)
    expected = bang_bang_time(d, lim.velocity[joint], lim.acceleration[joint])
    assert dur == pytest.approx([expected, expected], rel=0.02)
    with pytest.raises(MotioncompError, match="max_paths"):
        time_optimal_durations(q, lim, max_paths=0)


def reach_set(offset: np.ndarray, length: float = 0.2, n: int = 5, states: int = 9) -> np.ndarray:
    """End-effector paths (n, states, 3) moving ``length`` along +x with a constant-rate sideways ``offset``."""
    s = np.linspace(0, 1, states)[None, :, None]
    start = np.array([0.45, 0.0, 0.4]) + np.arange(n)[:, None, None] * 0.01
    return start + s * (np.array([length, 0.0, 0.0]) + offset)


def test_reach_endpoint_error_on_known_offset():
    ee = reach_set(np.array([0.0, 0.003, -0.004]))
    err = reach_endpoint_error(ee, "reach+x")
    assert err["off_axis"] == pytest.approx(np.full(5, 0.005)) and err["along"] == pytest.approx(np.full(5, 0.2))
    assert reach_endpoint_error(ee, "reach-x")["along"] == pytest.approx(np.full(5, -0.2))
    assert reach_endpoint_error(ee, "reach+y")["off_axis"] == pytest.approx(np.full(5, np.hypot(0.2, 0.004)))
    assert reach_axis("reach-z*0.5") == pytest.approx([0, 0, -1])
    for other in ("circle-yz", "reach+x|reach+y", "reach+x&circle-yz", "1*reach+x, 1*reach+y", "", None):
        assert reach_axis(other) is None and reach_endpoint_error(ee, other) is None


def test_joint_limit_counting():
    lim = fr3_limits()
    q = polynomial_paths(np.zeros((4, 7)), b=0.0)
    q[1, 10, 2] = lim.upper[2] + 0.1
    q[3, 20, 5] = lim.lower[5] - 0.3
    q[3, 21, 0] = lim.upper[0] + 0.05
    res = joint_limit_violations(q, lim)
    assert res["outside"] == 2 and res["fraction"] == 0.5
    assert res["worst_rad"] == pytest.approx(0.3) and res["min_margin_rad"] == pytest.approx(-0.3)
    inside = joint_limit_violations(q[[0, 2]], lim)
    assert inside["outside"] == 0 and inside["worst_rad"] == 0.0 and inside["min_margin_rad"] > 0


def test_summary_ratios_endpoint_and_json():
    a = np.random.default_rng(0).uniform(-0.2, 0.2, (6, 7))
    ref_q = polynomial_paths(a, states=17)
    noisy_q = ref_q.copy()
    noisy_q[:, 5:, :] += 1e-3 * (-1) ** np.arange(12)[None, :, None]
    reference = TrajectorySet(q=ref_q, ee=reach_set(np.zeros(3), n=6, states=17), meta={"spec": "reach+x", "dt": H})
    samples = TrajectorySet(q=noisy_q, ee=reach_set(np.array([0, 0.01, 0]), n=6, states=17))
    res = smoothness_summary(samples, reference, max_duration_paths=3)
    assert res == smoothness_summary(samples, reference, max_duration_paths=3)  # deterministic
    json.dumps(res, allow_nan=False)
    s, r = res["samples"], res["reference"]
    assert res["jerk_ratio"] == pytest.approx(trajectory_jerk(noisy_q).mean() / trajectory_jerk(ref_q).mean())
    assert res["jerk_ratio"] > 10 and res["duration_ratio"] > 1
    assert res["duration_ratio"] == pytest.approx(s["duration_median"] / r["duration_median"])
    assert s["duration_paths"] == 3 and s["duration_failed"] == 0 and s["n"] == 6
    assert s["endpoint"]["spec"] == "reach+x"  # taken from the reference's meta
    assert s["endpoint"]["off_axis_median"] == pytest.approx(0.01) and r["endpoint"]["off_axis_max"] < 1e-12
    assert r["dt"] == H and s["dt"] is None and s["limits"]["outside"] == 0
    text = "\n".join(format_smoothness(res))
    assert "jerk ratio" in text and "off-axis median 10.00" in text
    alone = smoothness_summary(reference, max_duration_paths=0)
    assert alone["reference"] is None and alone["jerk_ratio"] is None and alone["samples"]["duration_median"] is None


def test_summary_takes_precomputed_durations():
    a = np.random.default_rng(1).uniform(-0.2, 0.2, (5, 7))
    ref_q, fast_q = polynomial_paths(a, states=17), polynomial_paths(0.5 * a, states=17)
    reference, samples = TrajectorySet(q=ref_q), TrajectorySet(q=fast_q)
    timed = smoothness_summary(samples, reference, max_duration_paths=4)
    known = (time_optimal_durations(fast_q), time_optimal_durations(ref_q))
    given = smoothness_summary(samples, reference, max_duration_paths=4, durations=known)
    assert given == timed and given["samples"]["duration_paths"] == 4  # known durations are cut to the first 4
    scaled = smoothness_summary(samples, reference, max_duration_paths=None, durations=(known[0], 2 * known[1]))
    assert scaled["duration_ratio"] == pytest.approx(np.median(known[0]) / (2 * np.median(known[1])))
    assert scaled["reference"]["duration_paths"] == 5


def test_study_durations_time_every_path_once():
    from motioncomp.study import smoothness

    a = np.random.default_rng(2).uniform(-0.2, 0.2, (6, 7))
    q = polynomial_paths(a, states=17)
    first = smoothness.set_durations(TrajectorySet(q=q), None)
    np.testing.assert_allclose(first, time_optimal_durations(q))
    assert smoothness.set_durations(TrajectorySet(q=q.copy()), None) is first  # same content: not timed again
    assert len(smoothness.set_durations(TrajectorySet(q=q), 2)) == 2
    other = smoothness.set_durations(TrajectorySet(q=polynomial_paths(0.5 * a, states=17)), None)
    assert np.all(other < first)  # half the motion takes less time: a different set is timed anew
    sets = {"s": TrajectorySet(q=polynomial_paths(0.5 * a, states=17)), "g": TrajectorySet(q=q)}
    row = smoothness.smoothness_rows(sets, {"s": ["g"]}, None)["s"]
    assert row["reference"] == "g"
    assert row["duration_ratio"] == pytest.approx(np.median(other) / np.median(first))
    assert smoothness.note({"duration_paths": None}).endswith("all trajectories of each.")


def test_study_durations_kept_in_a_store_are_read_by_a_later_process(tmp_path, monkeypatch):
    from motioncomp.study import smoothness

    q = polynomial_paths(np.random.default_rng(3).uniform(-0.2, 0.2, (4, 7)), states=17)
    monkeypatch.setattr(smoothness, "_MEMO", type(smoothness._MEMO)())
    first = smoothness.set_durations(TrajectorySet(q=q), None, tmp_path)
    (stored,) = tmp_path.glob("*.npy")
    np.testing.assert_array_equal(np.load(stored), first)
    monkeypatch.setattr(smoothness, "_MEMO", type(smoothness._MEMO)())  # a fresh process: only the file is left

    def not_again(q):
        raise AssertionError("timed again")

    monkeypatch.setattr(smoothness, "time_optimal_durations", not_again)
    np.testing.assert_array_equal(smoothness.set_durations(TrajectorySet(q=q.copy()), None, tmp_path), first)
    with pytest.raises(AssertionError, match="timed again"):  # another set, or the same under other code: timed
        smoothness.set_durations(TrajectorySet(q=q[:2]), None, tmp_path)
    stored.write_bytes(b"torn")  # a damaged file is timed anew, not trusted
    monkeypatch.setattr(smoothness, "_MEMO", type(smoothness._MEMO)())
    with pytest.raises(AssertionError, match="timed again"):
        smoothness.set_durations(TrajectorySet(q=q), None, tmp_path)
