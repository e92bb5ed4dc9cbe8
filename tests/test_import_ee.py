"""``motioncomp import --ee``: end-effector recordings (CSV, .npz; with and without orientations) become FR3 joint
demonstrations through generate's DLS IK, whose forward kinematics follow the recorded path; episodes the IK cannot
track within --ee-tolerance, and starts out of reach, are rejected and counted."""

import numpy as np

from cli_helpers import run_cli
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.ik import ee_pose
from motioncomp.robot.kinematics import default_fk
from motioncomp.trajectories import load_trajectories

P0, R0 = ee_pose(home_qpos())
T = np.linspace(0, 2, 41)


def path(scale=1.0):
    s = np.pi * T / 2
    return P0 + scale * np.stack([0.1 * np.sin(s), 0.05 * (1 - np.cos(s)), -0.025 * T], axis=1)


def test_a_csv_path_becomes_joints_whose_fk_follows_it(tmp_path, capsys):
    p = path()
    rows = ["# teleop log", "timestamp_ms;ee_x;ee_y;ee_z"] + [f"{t * 1e3:.1f};{x:.17g};{y:.17g};{z:.17g}" for t, (x, y, z) in zip(T, p)]
    (tmp_path / "ee.csv").write_text("\n".join(rows) + "\n")
    code, cap = run_cli(["import", str(tmp_path / "ee.csv"), "--ee", "--out", str(tmp_path / "d"), "--horizon", "20"],
                        capsys)
    assert code == 0, cap.err
    ts = load_trajectories(tmp_path / "d")
    achieved = np.asarray(default_fk().ee(ts.q))[0]
    target = path()[::2]  # 21 states at 0.1 s: every other recorded frame
    assert ts.q.shape == (1, 21, 7) and np.abs(achieved - target).max() < 1e-3  # within a millimetre
    assert "end-effector episode 0: tracked: largest error" in cap.out and "0 of 1 rejected by the IK" in cap.out
    assert ts.meta["import"]["time_unit"] == "ms" and abs(ts.meta["dt"] - 0.1) < 1e-12


def test_npz_with_orientations_a_given_q0_and_rejections_by_tolerance(tmp_path, capsys):
    import mink

    turn = [mink.SO3.from_matrix(R0).multiply(mink.SO3.from_z_radians(0.3 * t / 2)).wxyz for t in T]
    fast = path().copy()
    fast[20:] += np.array([0.25, 0.0, 0.0])  # a 25 cm jump in one 50 ms step: beyond the joint-velocity bound
    np.savez(tmp_path / "ee.npz", ee=np.stack([path(), fast]), quat=np.stack([turn, turn]), t=T)
    np.save(tmp_path / "q0.npy", home_qpos()[None])
    code, cap = run_cli(["import", str(tmp_path / "ee.npz"), "--ee", "--out", str(tmp_path / "d"), "--horizon", "40",
                         "--q0", str(tmp_path / "q0.npy")], capsys)
    assert code == 0, cap.err
    assert "rejected end-effector episode 1: cannot be tracked: tracking error" in cap.out
    assert "at t = 1.00 s (--ee-tolerance 10 mm)" in cap.out and "1 of 2 rejected by the IK" in cap.out
    ts = load_trajectories(tmp_path / "d")
    fk = default_fk()
    assert len(ts) == 1 and np.abs(np.asarray(fk.ee(ts.q))[0] - path()).max() < 1e-3
    _, rot = ee_pose(ts.q[0, -1])
    assert np.isclose(np.arccos((np.trace(R0.T @ rot) - 1) / 2), 0.3, atol=2e-3)  # the recorded 0.3 rad turn


def test_targets_out_of_reach_and_bad_input_are_one_line_errors(tmp_path, capsys):
    far = path() + np.array([2.0, 0.0, 0.0])
    (tmp_path / "far.csv").write_text("t,x,y,z\n" + "\n".join(f"{t},{x},{y},{z}" for t, (x, y, z) in zip(T, far)))
    np.savez(tmp_path / "bad_quat.npz", ee=path(), quat=np.ones((41, 4)), t=T)
    np.savez(tmp_path / "six.npz", ee=np.zeros((41, 6)), t=T)
    cases = [("far.csv", [], "the first pose is out of reach (IK error"),
             ("bad_quat.npz", [], "not unit quaternions"),
             ("six.npz", [], "must have shape (N, K, 3) or (K, 3)"),
             ("far.csv", ["--ee-columns", "x,y"], "--ee-columns needs 3 position columns"),
             ("far.csv", ["--ee-tolerance", "0"], "--ee-tolerance must be a positive number"),
             ("far.csv", ["--units", "deg"], "do not apply to --ee recordings")]
    for name, extra, needle in cases:
        code, cap = run_cli(["import", str(tmp_path / name), "--ee", "--out", str(tmp_path / "x"), *extra], capsys)
        assert code == 2 and needle in cap.err and len(cap.err.strip().splitlines()) == 1, (name, cap.err)
        assert not (tmp_path / "x").exists()
