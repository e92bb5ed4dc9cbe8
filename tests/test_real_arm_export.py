"""Exports for a real FR3: 1 kHz libfranka streams (CSV, .npz) and ROS 2 bags (MCAP) read back and checked
against the FR3's limits row by row, the stream equal to what ``execute`` commands, and their refusals."""

import numpy as np
import pytest

from cli_helpers import run_cli
from motioncomp.data.generate import generate_demonstrations
from motioncomp.execution.reference import reference
from motioncomp.export.ros2 import DEFAULT_TOPIC, read_ros2_bag
from motioncomp.export.streams import read_stream
from motioncomp.robot.limits import fr3_limits
from motioncomp.trajectories import TrajectorySet, save_trajectories

DT = 1e-3
JOINTS = [f"fr3_joint{j}" for j in range(1, 8)]


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    ts = generate_demonstrations("reach+x|reach-z", 3, seed=0, horizon=12, progress=False)
    path = tmp_path_factory.mktemp("demos") / "ds"
    save_trajectories(path, ts)
    return path, ts


@pytest.fixture(scope="module")
def with_infeasible(tmp_path_factory, demos):
    """The demos plus one path that runs past joint 1's upper limit (trajectory 1)."""
    _, ts = demos
    lim = fr3_limits()
    bad = ts.q[0].copy()
    bad[:, 0] = np.linspace(lim.upper[0] - 0.2, lim.upper[0] + 0.1, len(bad))
    path = tmp_path_factory.mktemp("bad") / "mixed.npz"
    save_trajectories(path, TrajectorySet.from_joints(np.stack([ts.q[0], bad, ts.q[2]]), meta={"dt": 0.05}))
    return path


def assert_within_fr3_limits(q, qd, qdd):
    """Every consecutive pair of rows (1 ms apart) within velocity, acceleration and jerk limits; rest at both ends."""
    lim = fr3_limits()
    slack = 1 + 1e-9  # float rounding only
    assert (np.abs(np.diff(q, axis=0)) / DT <= lim.velocity * slack).all()
    assert (np.abs(qd) <= lim.velocity * slack).all()
    assert (np.abs(np.diff(qd, axis=0)) / DT <= 10.0 * slack).all()
    assert (np.abs(qdd) <= 10.0 * slack).all()
    assert (np.abs(np.diff(qdd, axis=0)) / DT <= 5000.0 * slack).all()
    assert (lim.margin(q) >= 0).all()
    for row in (0, -1):
        assert np.all(qd[row] == 0) and np.all(qdd[row] == 0)


def execute_stream(path):
    """What execute commands for ``path`` at speed 1 (the reference stream, without the rest rows)."""
    return reference(path, fr3_limits(), 1.0, DT)[0]


@pytest.mark.parametrize("fmt", ["csv", "npz"])
def test_stream_rows_within_fr3_limits_from_rest_to_rest(demos, tmp_path, capsys, fmt):
    src, ts = demos
    out = tmp_path / f"stream.{fmt}"
    code, cap = run_cli(["export", str(src), "--out", str(out), "--format", fmt], capsys)
    assert code == 0, cap.err
    cols, header = read_stream(out)
    assert header["units"] == {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2"}
    assert header["limits"]["jerk_rad_s3"] == [5000.0] * 7 and header["limits"]["acceleration_rad_s2"] == [10.0] * 7
    assert header["source"] == str(src.resolve()) and header["written"] == [0, 1, 2]
    assert sorted(set(cols["trajectory"].tolist())) == [0, 1, 2]
    for i in range(3):
        rows = cols["trajectory"] == i
        q, qd, qdd, t = cols["position"][rows], cols["velocity"][rows], cols["acceleration"][rows], cols["t"][rows]
        assert np.allclose(np.diff(t), DT, rtol=0, atol=1e-12) and t[0] == 0
        assert_within_fr3_limits(q, qd, qdd)
        ref = execute_stream(ts.q[i])
        assert np.array_equal(q[1:-1], ref.q) and np.array_equal(qdd[1:-1], ref.qdd)  # CSV: 17 digits round-trip
        assert np.allclose(q[0], ts.q[i, 0], atol=1e-12) and np.allclose(q[-1], ts.q[i, -1], atol=1e-9)


def test_ros2_bag_read_back_equals_the_timed_paths(demos, tmp_path, capsys):
    src, ts = demos
    out = tmp_path / "motions.mcap"
    code, cap = run_cli(["export", str(src), "--out", str(out), "--format", "ros2"], capsys)
    assert code == 0, cap.err
    messages, meta = read_ros2_bag(out, DEFAULT_TOPIC)
    assert len(messages) == 3
    assert meta["source"] == str(src.resolve()) and meta["source_meta"]["spec"] == ts.meta["spec"]
    for i, (names, timed) in enumerate(messages):
        assert names == JOINTS
        ref = execute_stream(ts.q[i])
        assert np.abs(timed.q[1:-1] - ref.q).max() <= 1e-9
        assert np.all(np.diff(timed.t) > 0) and timed.t[0] == 0
        assert np.abs(timed.t - np.arange(len(timed.t)) * DT).max() < 1e-9  # ns resolution
        assert_within_fr3_limits(timed.q, timed.qd, timed.qdd)


def test_ros2_topic_and_speed(demos, tmp_path, capsys):
    src, ts = demos
    out = tmp_path / "slow.mcap"
    code, cap = run_cli(["export", str(src), "--out", str(out), "--format", "ros2", "--topic", "/arm/traj",
                         "--speed", "0.5"], capsys)
    assert code == 0, cap.err
    assert read_ros2_bag(out, DEFAULT_TOPIC)[0] == []
    (names, slow), = read_ros2_bag(out, "/arm/traj")[0][:1]
    fast = execute_stream(ts.q[0])
    assert slow.duration > 1.9 * fast.duration  # half the velocity and a quarter of the acceleration
    assert np.abs(np.diff(slow.qdd, axis=0)).max() / DT <= 5000 * 0.125 * (1 + 1e-9)  # jerk x speed^3


def test_infeasible_trajectory_is_an_error_unless_skipped(with_infeasible, tmp_path, capsys):
    out = tmp_path / "b.mcap"
    code, cap = run_cli(["export", str(with_infeasible), "--out", str(out), "--format", "ros2"], capsys)
    assert code == 2 and not out.exists() and not list(tmp_path.iterdir())
    assert len(cap.err.strip().splitlines()) == 1
    assert "1 of 3 trajectories cannot be timed" in cap.err and "1 (leaves the joint limits by 0.1" in cap.err
    code, cap = run_cli(["export", str(with_infeasible), "--out", str(out), "--format", "ros2",
                         "--skip-infeasible"], capsys)
    assert code == 0 and "not written: 1 of 3 trajectories cannot be timed" in cap.out and "1 (leaves" in cap.out
    messages, meta = read_ros2_bag(out)
    assert len(messages) == 2 and meta["written"] == [0, 2] and "joint limits" in meta["skipped"]["1"]


def test_bad_outputs_are_refused_and_nothing_is_written(demos, tmp_path, capsys):
    src, _ = demos
    cases = [
        (src / "bag.mcap", "lies inside the input"),
        (tmp_path / "bag.bag", "a ros2 export is a .mcap file"),
        (tmp_path / "dir.mcap", "is an existing directory"),
    ]
    (tmp_path / "dir.mcap").mkdir()
    before = sorted(p.name for p in src.iterdir())
    for out, message in cases:
        code, cap = run_cli(["export", str(src), "--out", str(out), "--format", "ros2"], capsys)
        assert code == 2 and message in cap.err and len(cap.err.strip().splitlines()) == 1, cap.err
    assert sorted(p.name for p in src.iterdir()) == before
    existing = tmp_path / "old.csv"
    existing.write_text("keep")
    code, cap = run_cli(["export", str(src), "--out", str(existing), "--format", "csv"], capsys)
    assert code == 2 and "--overwrite" in cap.err and existing.read_text() == "keep"
    code, cap = run_cli(["export", str(src), "--out", str(tmp_path / "s.csv"), "--format", "csv", "--topic", "/x"],
                        capsys)
    assert code == 2 and "--topic applies to --format ros2 only" in cap.err


def test_flags_of_other_formats_are_refused(demos, tmp_path, capsys):
    src, _ = demos
    code, cap = run_cli(["export", str(src), "--out", str(tmp_path / "s.csv"), "--format", "csv", "--fps", "10"], capsys)
    assert code == 2 and "--fps applies to --format lerobot only" in cap.err
    code, cap = run_cli(["export", str(src), "--out", str(tmp_path / "lr"), "--speed", "0.5"], capsys)
    assert code == 2 and "--speed, --topic and --skip-infeasible apply to" in cap.err
    assert not list(tmp_path.iterdir())
