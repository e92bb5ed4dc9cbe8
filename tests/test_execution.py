"""Execution in MuJoCo physics: tracking, limits, saturation, jerk limiting, collisions, the CLI and its video."""

import json

import numpy as np
import pytest

from motioncomp.execution import (ImpedanceController, configuration_contacts, execute_file, execute_trajectories,
                                  jerk_limited, load_result, physics_model, simulate, stream_jerk)
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.limits import fr3_limits
from motioncomp.robot.timing import TimedTrajectory, time_optimal
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet, save_trajectories

STEP = np.array([0.3, 0.2, 0.0, 0.2, 0.0, 0.2, 0.3])
FLOOR_Q = home_qpos() + np.array([0, 1.5, 0, 0.37, 0, 0, 0])  # leaning forward, elbow open: hand in the floor
FOLDED_Q = home_qpos() + np.array([0, 0, 0, -1.43, 0, -0.97, 0])  # elbow shut, wrist folded onto the arm


def straight(delta: np.ndarray, n: int = 21, start: np.ndarray | None = None) -> np.ndarray:
    start = home_qpos() if start is None else start
    return start + np.linspace(0, 1, n)[:, None] * delta


def test_straight_motion_tracks_within_1mm_and_is_executable():
    res = execute_trajectories(straight(STEP)[None])
    r = res.records
    assert r["executable"][0] and r["reasons"][0] == ""
    assert r["track_max"][0] < 1e-3 and r["track_mean"][0] <= r["track_max"][0]
    assert r["saturation"][0] == 0 and r["peak_jerk"][0] <= 5000 * (1 + 1e-9)
    assert not r["self_collision"][0] and not r["floor_collision"][0]
    # the simulated arm ends where it was sent, and the commanded stream starts and ends on the path
    n = res.length[0]
    assert np.abs(res.q_sim[0, n - 1] - straight(STEP)[-1]).max() < 1e-3
    assert np.allclose(res.q_cmd[0, 0], home_qpos()) and np.allclose(res.q_cmd[0, n - 1], straight(STEP)[-1])


def test_path_beyond_a_joint_limit_is_not_executable():
    lim = fr3_limits()
    start = home_qpos()
    delta = np.zeros(7)
    delta[0] = lim.upper[0] + 0.1 - start[0]
    r = execute_trajectories(straight(delta, start=start)[None]).records
    assert not r["executable"][0]
    assert r["path_margin"][0] == pytest.approx(-0.1)
    assert "path_outside_limits: by 0.1 rad" in r["reasons"][0]


def test_too_fast_reference_saturates_and_is_flagged():
    r = execute_trajectories(straight(STEP)[None], speed=3.0).records
    assert not r["executable"][0]
    assert r["saturation"][0] > 0 and r["torque_ratio"][0] > 1
    assert "torque_saturation" in r["reasons"][0] and "jerk" in r["reasons"][0]


def test_jerk_limiting_bounds_jerk_and_keeps_velocity_and_acceleration_limits():
    lim = fr3_limits()
    raw = time_optimal(straight(STEP), lim)
    assert stream_jerk(raw.qdd, 1e-3).max() > 5000  # toppra's piecewise-constant acceleration
    smooth = jerk_limited(raw, lim.jerk, 1e-3)
    assert stream_jerk(smooth.qdd, 1e-3).max() <= 5000 * (1 + 1e-9)
    assert np.all(np.abs(smooth.qd).max(0) <= np.abs(raw.qd).max(0) + 1e-12)
    assert np.abs(smooth.qdd).max() <= np.abs(raw.qdd).max() + 1e-12
    assert np.allclose(smooth.q[0], raw.q[0]) and np.allclose(smooth.q[-1], raw.q[-1])
    assert 0 < smooth.duration - raw.duration < 0.02


def test_feedforward_alone_holds_the_arm_against_gravity():
    """With zero gains only ID acts: the arm stays put, so the menagerie actuators really are off."""
    model = physics_model()
    ctrl = ImpedanceController(model, fr3_limits(), stiffness=(0.0,) * 7, damping=(0.0,) * 7)
    hold = TimedTrajectory(np.zeros(1), home_qpos()[None], np.zeros((1, 7)), np.zeros((1, 7)))
    out = simulate(hold, ctrl, settle_s=0.3)
    assert np.abs(out.q - home_qpos()).max() < 1e-3
    assert not out.saturated.any()


def test_contact_classification_on_constructed_configurations():
    model = physics_model()
    assert configuration_contacts(model, home_qpos()) == (False, False)
    assert configuration_contacts(model, FLOOR_Q) == (False, True)
    assert configuration_contacts(model, FOLDED_Q) == (True, False)


def test_motion_into_the_floor_is_a_floor_collision():
    r = execute_trajectories(straight(FLOOR_Q - home_qpos())[None]).records
    assert r["floor_collision"][0] and not r["executable"][0]
    assert "floor_collision" in r["reasons"][0]


@pytest.mark.parametrize("bad, message", [
    (np.full((1, 5, 7), np.nan), "NaN"),
    (np.zeros((1, 5, 6)), "shape"),
    (np.zeros((5, 7)), "shape"),
])
def test_bad_trajectories_give_one_line_errors(bad, message):
    with pytest.raises(MotioncompError, match=message) as e:
        execute_trajectories(bad)
    assert "\n" not in str(e.value)


def test_non_positive_speed_is_an_error():
    with pytest.raises(MotioncompError, match="speed"):
        execute_trajectories(straight(STEP)[None], speed=0.0)


@pytest.mark.slow
def test_cli_execute_file_video_and_refusals(tmp_path, capsys):
    from motioncomp.cli.main import main

    src = tmp_path / "set.npz"
    save_trajectories(src, TrajectorySet(q=np.stack([straight(STEP), straight(-STEP)]), meta={"spec": "test"}))
    out, js, mp4 = tmp_path / "exec.npz", tmp_path / "exec.json", tmp_path / "exec.mp4"
    main(["execute", str(src), "--out", str(out), "--json", str(js), "--video", str(mp4), "--no-progress"])
    summary = json.loads(js.read_text())
    assert summary["n"] == 2 and summary["fraction_executable"] == 1.0 and summary["median_track_max_m"] < 1e-3
    res = load_result(out)
    assert res.q_sim.shape == res.q_cmd.shape == (2, res.length.max(), 7) and res.records["executable"].all()
    import imageio.v2 as iio

    frames = [f for f in iio.get_reader(mp4)]
    assert len(frames) == int((res.length.max() - 1) * res.dt * 30) + 1  # real time at 30 fps
    with pytest.raises(SystemExit) as e:
        main(["execute", str(src), "--out", str(out), "--no-progress"])
    assert e.value.code == 2 and "existing execution record: pass --overwrite" in capsys.readouterr().err


def test_failure_writes_nothing(tmp_path):
    src = tmp_path / "bad.npz"
    q = np.stack([straight(STEP), straight(STEP)])
    q[1, 3, 2] = np.nan
    np.savez(src, q=q)
    with pytest.raises(MotioncompError, match="NaN"):
        execute_file(src, tmp_path / "out.npz", json_path=tmp_path / "out.json")
    assert not list(tmp_path.glob("out*")) and not list(tmp_path.glob(".out*"))


def test_untimeable_and_stationary_paths_are_recorded(monkeypatch):
    import motioncomp.execution.execute as ex

    real = ex.reference

    def no_timing(path, *args):  # as toppra does for a path it cannot time; a path that stays put times fine
        if np.allclose(path[0], path[-1]):
            return real(path, *args)
        raise MotioncompError("toppra found no feasible timing for the path under the given limits")

    monkeypatch.setattr(ex, "reference", no_timing)
    still = np.repeat(home_qpos()[None], 21, 0)
    res = execute_trajectories(np.stack([straight(STEP), still]))
    r = res.records
    assert not r["executable"][0] and r["reasons"][0].startswith("timing: toppra found no feasible timing")
    assert np.isnan(r["track_max"][0])
    assert r["executable"][1] and r["duration"][1] == 0 and res.length[1] == 201  # the settle hold only
    summary = ex.summarize(res)
    assert summary["fraction_executable"] == 0.5 and summary["reasons"] == {"timing": 1}
    assert summary["median_track_max_m"] == pytest.approx(r["track_max"][1])


def test_paths_slower_than_the_cap_are_recorded_without_simulation():
    res = execute_trajectories(straight(STEP)[None], speed=0.25, max_duration_s=0.5)
    r = res.records
    assert not r["executable"][0] and r["reasons"][0].startswith("too_slow:")
    assert r["duration"][0] > 0.5 and np.isnan(r["track_max"][0]) and res.length[0] == 1
    fast = execute_trajectories(straight(STEP)[None], max_duration_s=10.0)
    assert fast.records["executable"][0] and fast.records["duration"][0] < 10.0


def test_physics_video_tiles_say_what_and_how_long():
    from motioncomp.viz.physics_video import stream_labels

    assert stream_labels(np.array([951, 1001]), 0.001) == ["#0, 0.95 s", "#1, 1.00 s"]
    assert stream_labels(np.array([501]), 0.002, ["product ddpm #0"]) == ["product ddpm #0, 1.00 s"]


def test_absurd_paths_are_refused_without_timing_them():
    """Values x 1e6 once sampled ~1e5 s of timing at 1 ms (a hang): now recorded, not timed, in no time."""
    import time

    from motioncomp.robot.timing import TimingTooLong, duration_lower_bound, time_optimal

    lim = fr3_limits()
    far = straight(STEP)[None] * 1e6
    t0 = time.perf_counter()
    r = execute_trajectories(np.concatenate([far, far[:, :1].repeat(far.shape[1], 1)])).records
    assert time.perf_counter() - t0 < 5.0
    assert not r["executable"].any() and all(x.startswith("path_outside_limits:") for x in r["reasons"])
    assert all(x.endswith("(not timed)") for x in r["reasons"])
    # the bound is each joint's travel over its velocity limit: a lower bound of toppra's duration
    path = straight(STEP)
    bound = duration_lower_bound(path, lim)
    assert bound == pytest.approx(np.abs(STEP / lim.velocity).max()) and bound <= time_optimal(path, lim).duration
    with pytest.raises(TimingTooLong, match="not timed"):
        time_optimal(path, lim.scaled(1e-4), max_duration=10.0)
