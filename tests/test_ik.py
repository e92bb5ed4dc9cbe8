"""Differential IK: reaches reachable targets, tracks paths, never leaves the joint limits."""

import numpy as np
import pytest

from motioncomp.robot.fr3 import home_qpos, joint_limits
from motioncomp.robot.ik import FR3_MAX_JOINT_VELOCITY, DiffIK, IKConfig, ee_pose
from motioncomp.robot.workspace import START_BOX, random_initial_states


@pytest.fixture(scope="module")
def ik():
    return DiffIK()


def test_solve_reaches_reachable_targets_within_1mm(ik):
    rng = np.random.default_rng(0)
    lo, hi = joint_limits()
    for _ in range(6):
        # a target known to be reachable: the pose of a random configuration near home
        q_true = np.clip(home_qpos() + rng.uniform(-0.4, 0.4, 7), lo + 0.1, hi - 0.1)
        pos, rot = ee_pose(q_true)
        q, err = ik.solve(pos, rot)
        got_pos, got_rot = ee_pose(q)
        assert err < 1e-3
        assert np.linalg.norm(got_pos - pos) < 1e-3
        assert np.abs(got_rot - rot).max() < 1e-2
        assert np.all(q >= lo) and np.all(q <= hi)


def test_track_follows_a_line_within_1mm_and_respects_velocity_limits(ik):
    q0 = home_qpos()
    p0, r0 = ik.pose(q0)
    s = np.arange(1, 41) / 40
    line = p0 + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, [-0.15, 0.1, -0.1])
    res = ik.track(q0, line)
    assert res.q.shape == (41, 7) and res.ee.shape == (41, 3)
    np.testing.assert_array_equal(res.q[0], q0)
    assert res.max_error < 1e-3
    assert res.orientation_error.max() < 1e-2  # orientation held
    np.testing.assert_allclose([ee_pose(q)[0] for q in res.q[::8]], res.ee[::8], atol=1e-9)
    speed = np.abs(np.diff(res.q, axis=0)) / ik.config.dt
    assert np.all(speed <= ik.config.velocity_fraction * FR3_MAX_JOINT_VELOCITY + 1e-9)
    assert res.within_limits


def test_unreachable_target_never_leaves_joint_limits():
    ik = DiffIK(IKConfig(singular_threshold=0.0))  # undamped, so the stretch presses a joint limit
    q0 = home_qpos()
    p0, _ = ik.pose(q0)
    # 1.5 m straight down, far outside the workspace: the shoulder (joint 2) folds into its limit
    far = p0 + np.linspace(0, 1, 60)[:, None] * np.array([0.0, 0.0, -1.5])
    res = ik.track(q0, far)
    lo, hi = joint_limits()
    margin = ik.config.limit_margin
    assert res.max_error > 0.1  # it cannot get there ...
    assert np.all(res.q >= lo + margin - 1e-9) and np.all(res.q <= hi - margin + 1e-9)  # ... and stays inside
    assert res.within_limits
    assert np.min(np.minimum(res.q - lo, hi - res.q)) < margin + 0.05  # some joint did press its limit


def test_limit_margin_is_configurable():
    wide = DiffIK(IKConfig(limit_margin=0.3))
    lo, hi = joint_limits()
    q0 = home_qpos()
    p0, _ = wide.pose(q0)
    res = wide.track(q0, p0 + np.linspace(0, 1, 40)[:, None] * np.array([1.5, 0.3, -1.0]))
    assert np.all(res.q >= lo + 0.3 - 1e-9) and np.all(res.q <= hi - 0.3 + 1e-9)


def test_random_initial_states_in_box_gripper_down(ik):
    q0 = random_initial_states(5, np.random.default_rng(0), ik)
    assert q0.shape == (5, 7)
    _, r_home = ee_pose(home_qpos())
    for q in q0:
        pos, rot = ee_pose(q)
        for x, (a, b) in zip(pos, START_BOX):
            assert a - 1e-4 <= x <= b + 1e-4
        assert rot[2, 2] < -0.99  # the tool z axis points down
        angle = np.arccos(np.clip((np.trace(rot.T @ r_home) - 1) / 2, -1, 1))
        assert angle < np.deg2rad(6)  # home orientation plus small noise
        assert ik.within_limits(q)
    again = random_initial_states(5, np.random.default_rng(0), ik)
    np.testing.assert_array_equal(q0, again)
    assert not np.allclose(q0, random_initial_states(5, np.random.default_rng(1), ik))


# a seed-0 reach+x start (demo 8 before the fix) whose 24 cm reach ends at a singularity of the 6-D task
STRETCH_Q0 = np.array([0.1706, -0.1545, 0.1995, -1.9802, 0.0169, 1.83, -0.4563])


def _reach(ik, q0, distance):
    p0, _ = ik.pose(q0)
    s = np.arange(1, 65) / 64
    return ik.track(q0, p0 + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, [distance, 0.0, 0.0]))


def test_singularity_robust_damping_stops_the_chatter_into_a_singularity():
    from motioncomp.data.quality import chatter, jerk_norms

    plain = _reach(DiffIK(IKConfig(singular_threshold=0.0)), STRETCH_Q0, 0.2411)
    damped = _reach(DiffIK(), STRETCH_Q0, 0.2411)
    assert chatter(plain.q) and jerk_norms(plain.q).max() > 0.3  # joints 2, 4, 6 flip by ~0.1 rad a step
    assert not chatter(damped.q) and jerk_norms(damped.q).max() < 0.02
    assert damped.max_error < 5e-3


def test_damping_leaves_paths_clear_of_singularities_unchanged(ik):
    plain = _reach(DiffIK(IKConfig(singular_threshold=0.0)), home_qpos(), -0.15)
    np.testing.assert_array_equal(_reach(ik, home_qpos(), -0.15).q, plain.q)


# seed-77 reach+x demo 81's start (rounded): tracking its 23 cm reach with a solve count that
# depended on the residual added a second solve at step 39 and kinked joint 3 (|Δ³q| 3.1 mrad)
KINK_Q0 = np.array([-0.1266, -0.18, -0.1764, -2.0773, -0.0818, 1.9236, -1.0123])


def test_tracking_adds_no_kink_to_the_primitive_path(ik):
    from motioncomp.data.quality import STEP_RESIDUAL, reference_path
    from motioncomp.robot.jacobian import SiteJacobian

    res = _reach(ik, KINK_Q0, 0.2304)
    s = np.arange(65) / 64
    targets = res.ee[0] + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, [0.2304, 0.0, 0.0])
    own = reference_path(KINK_Q0, targets, SiteJacobian(ik.model))  # the primitive's own joint path
    peak, own_peak = (np.abs(np.diff(x, 3, axis=0)).max() for x in (res.q, own))
    assert peak <= 1.1 * own_peak  # the kink made it 6.9x
    assert res.max_error < STEP_RESIDUAL


def test_track_reports_how_close_the_path_came_to_the_singularity(ik):
    from motioncomp.robot.jacobian import SiteJacobian

    into = _reach(ik, STRETCH_Q0, 0.2411)  # drives into the stretched-arm singularity
    clear = _reach(ik, home_qpos(), -0.15)
    jac = SiteJacobian(ik.model)
    for res in (into, clear):  # every state but the last starts a solve; the last is checked too
        assert res.min_sigma <= jac.terms(res.q).sigma.min() + 1e-9
    assert into.min_sigma < 0.01 < 0.03 < clear.min_sigma
    assert _reach(DiffIK(IKConfig(singular_threshold=0.0)), home_qpos(), -0.15).min_sigma == np.inf  # damping off
