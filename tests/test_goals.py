"""Joint goals for end pinning (motioncomp.constraints.goals, .ends) and `sample`/`compose --end` from the CLI."""

import numpy as np
import pytest
from cli_helpers import run_cli
from explore_runs import tiny_runs  # noqa: F401  (module fixture)

from motioncomp.constraints.ends import resolve_end
from motioncomp.constraints.goals import GoalPose, check_goal_point, goal_pose, keep_ends, solve_goal
from motioncomp.diffusion.representation import Representation
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.kinematics import default_fk
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene import Scene, Sphere
from motioncomp.scene.collide import SceneChecker
from motioncomp.trajectories import load_trajectories

BSPLINE = Representation.for_robot(kind="bspline", horizon=16)


def test_goal_poses_from_three_six_and_seven_numbers():
    p = goal_pose([0.4, 0.1, 0.5])
    assert p.rotation is None and np.allclose(p.position, [0.4, 0.1, 0.5])
    yaw = goal_pose([0.4, 0.1, 0.5, 0.0, 0.0, np.pi / 2]).rotation  # 90° about z
    assert np.allclose(yaw, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    quat = goal_pose([0.4, 0.1, 0.5, np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]).rotation  # the same rotation
    assert np.allclose(quat, yaw, atol=1e-12)
    with pytest.raises(MotioncompError, match="got 4 numbers"):
        goal_pose([0.4, 0.1, 0.5, 1.0])
    with pytest.raises(MotioncompError, match="unit length"):
        goal_pose([0.4, 0.1, 0.5, 0.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("scene,point,match", [
    (Scene(), (0.4, 0.0, -0.5), "not above the floor"),
    (Scene((), 0.2), (0.4, 0.0, 0.1), "not above the table (z = 0.200 m)"),
    (Scene((Sphere((0.4, 0.0, 0.5), 0.05, name="ball"),)), (0.41, 0.0, 0.5), "inside obstacle 'ball' (4.0 cm deep)"),
])
def test_goals_below_the_floor_or_table_or_inside_an_obstacle_are_refused(scene, point, match):
    with pytest.raises(MotioncompError, match=match.replace("(", r"\(").replace(")", r"\)")):
        check_goal_point(scene, np.array(point))


def test_an_ik_goal_reaches_the_pose_and_is_the_solution_nearest_each_samples_end():
    rng = np.random.default_rng(0)
    ends = home_qpos()[None] + 0.15 * rng.standard_normal((4, 7))
    target = default_fk().ee(ends[0]) + np.array([0.03, 0.0, 0.0])
    goals = solve_goal(GoalPose(target), Scene(), ends)
    assert goals.shape == (4, 7)
    assert np.linalg.norm(default_fk().ee(goals) - target, axis=1).max() < 2e-3
    # each row's goal is at least as near its own end as any other row's goal is
    d = np.linalg.norm(ends[:, None] - goals[None], axis=-1)
    assert np.all(np.diag(d) <= d.min(1) + 1e-12)


def test_an_unreachable_goal_names_the_distance():
    """Straight above the base, hand pointing down: 0.82 m from the shoulder, but the IK ends 26 cm away. (Without
    an orientation the same point is reached: the solve lets the hand's orientation go where it must.)"""
    ends = np.tile(home_qpos(), (2, 1))
    with pytest.raises(MotioncompError, match=r"out of the FR3's reach here: the closest IK solution .* ends \d+\.\d cm"):
        solve_goal(goal_pose([0.0, 0.0, 1.15, np.pi, 0.0, 0.0]), Scene(), ends)
    reached = solve_goal(goal_pose([0.0, 0.0, 1.15]), Scene(), ends)
    assert np.linalg.norm(default_fk().ee(reached) - [0.0, 0.0, 1.15], axis=1).max() < 2e-3


def test_kept_ends_move_off_an_obstacle_only_where_they_touch_it():
    ends = np.tile(home_qpos(), (3, 1))
    ends[1:, 0] += [0.6, -0.6]
    hand = default_fk().ee(ends[0])
    scene = Scene((Sphere(tuple(hand + np.array([0.0, 0.0, 0.09])), 0.03),))  # touches the hand of row 0 only
    hit = SceneChecker(scene).collides(ends[:, None])
    assert hit.tolist() == [True, False, False]
    goals, active = keep_ends(scene, ends)
    assert active.all() and not SceneChecker(scene).collides(goals[:, None]).any()
    np.testing.assert_array_equal(goals[1:], ends[1:])
    # the hand moved locally (measured 6.8 cm: the 2 cm margin is asked of the spheres, which are larger than the
    # meshes), less than the hand is wide
    assert np.linalg.norm(default_fk().ee(goals[0]) - hand) < 0.10


def test_an_end_inside_a_large_obstacle_is_left_free():
    ends = np.tile(home_qpos(), (1, 1))
    goals, active = keep_ends(Scene((Sphere(tuple(default_fk().ee(ends[0])), 0.25),)), ends)
    assert active.tolist() == [False]


def test_end_modes_resolve_by_scene_goal_representation_and_sampler():
    ball = Scene((Sphere((0.3, 0.4, 0.5), 0.05),))
    goal = GoalPose(np.array([0.4, 0.0, 0.5]))
    assert resolve_end("auto", ball, None, BSPLINE) == "keep"
    assert resolve_end("auto", Scene(), goal, BSPLINE) == "goal"
    assert resolve_end("auto", Scene((), 0.0), None, BSPLINE) == "free"  # a table alone does not move the end
    assert resolve_end("free", ball, goal, BSPLINE) == "free"
    assert resolve_end("auto", ball, None, BSPLINE, "mala") == "free"
    with pytest.raises(MotioncompError, match="the hmc sampler cannot pin the end"):
        resolve_end("keep", ball, None, BSPLINE, "hmc")


def test_sample_with_a_goal_pins_the_end_at_it(tiny_runs, tmp_path, capsys):  # noqa: F811
    goal = default_fk().ee(home_qpos()) + np.array([0.0, 0.03, -0.03])
    out = tmp_path / "g.npz"
    code, cap = run_cli(["sample", str(tiny_runs[0]), "--out", str(out), "--n", "3", "--no-progress",
                         "--goal", ",".join(f"{v:.4f}" for v in goal)], capsys)
    assert code == 0, cap.err
    ts = load_trajectories(out)
    c = ts.meta["constraints"]
    assert c["end_pin"]["end"] == "goal" and c["end"] == "auto"
    assert max(c["goal_error"]) < 2.5e-3  # the IK tolerance (2 mm) and the goal's 4-digit rounding
    np.testing.assert_allclose(ts.q[:, -1], c["end_pin"]["q_goal"], atol=1e-5)


def test_sample_in_a_scene_keeps_each_samples_own_end_and_free_leaves_it(tiny_runs, tmp_path, capsys):  # noqa: F811
    common = ["--n", "3", "--no-progress", "--seed", "2", "--obstacle", "sphere:0.3,0.4,0.5,0.05"]
    keep, free = tmp_path / "k.npz", tmp_path / "f.npz"
    assert run_cli(["sample", str(tiny_runs[0]), "--out", str(keep), *common], capsys)[0] == 0
    assert run_cli(["sample", str(tiny_runs[0]), "--out", str(free), *common, "--end", "free"], capsys)[0] == 0
    k, f = load_trajectories(keep), load_trajectories(free)
    pin = k.meta["constraints"]["end_pin"]
    assert pin["end"] == "keep" and pin["pinned_rows"] == 3 and pin["left_free"] == 0
    np.testing.assert_allclose(k.q[:, -1], pin["q_goal"], atol=1e-5)
    assert f.meta["constraints"]["end_pin"] == {"end": "free"}
    assert np.abs(f.q[:, -1] - np.asarray(pin["q_goal"])).max() > 1e-3


@pytest.mark.parametrize("args,match", [
    (["--goal", "0.4,0,-0.05"], "not above the floor"),
    (["--goal", "0.4,0.0,0.5,1"], "got 4 numbers"),
    (["--goal", "0.4,x,0.5"], "--goal must be numbers separated by ','"),
    (["--goal", "0.4,nan,0.5"], "--goal must be finite numbers, got 0.4, nan, 0.5"),
    (["--select", "3"], "--select chooses among constrained candidates"),
    (["--obstacle", "sphere:0.45,0.0,0.5,0.05", "--goal", "0.45,0.0,0.51"], "inside obstacle 'sphere_0'"),
    (["--goal", "0.0,0.0,1.15,3.14159,0,0"], "out of the FR3's reach here"),
    (["--goal", "0.02,0.0,0.05"], "puts the arm into itself"),  # the hand inside the base
    (["--sampler", "mala", "--goal", "0.4,0,0.5", "--end", "keep"], "cannot pin the end"),
])
def test_bad_goals_fail_in_one_line_and_write_nothing(tiny_runs, tmp_path, capsys, args, match):  # noqa: F811
    out = tmp_path / "bad.npz"
    code, cap = run_cli(["sample", str(tiny_runs[0]), "--out", str(out), "--n", "2", "--no-progress", *args], capsys)
    assert code == 2 and match in cap.err and len(cap.err.strip().splitlines()) == 1, cap.err
    assert not out.exists()


def test_best_of_keeps_each_starts_clear_candidate_then_the_lowest_cost():
    from motioncomp.constraints.ends import best_of

    q = np.tile(home_qpos(), (6, 2, 1))  # 3 starts x 2 candidates (rows i and i + 3)
    q[3:, :, 0] += 0.8  # the second candidates turn away from the ball
    ball = Scene((Sphere(tuple(default_fk().ee(home_qpos()) + np.array([0.0, 0.0, 0.09])), 0.03),))
    pick, cost = best_of(ball, q, 2)
    assert pick.tolist() == [3, 4, 5] and (cost >= 0).all()
    assert best_of(Scene(), q, 2)[0].tolist() == [0, 1, 2]
    with pytest.raises(MotioncompError, match="does not divide"):
        best_of(ball, q[:5], 2)


def test_sample_with_select_keeps_one_clear_sample_per_start(tiny_runs, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "s.npz"
    code, cap = run_cli(["sample", str(tiny_runs[0]), "--out", str(out), "--n", "2", "--no-progress", "--select", "3",
                         "--obstacle", "sphere:0.3,0.4,0.5,0.05"], capsys)
    assert code == 0, cap.err
    ts = load_trajectories(out)
    sel = ts.meta["constraints"]["scene"] and ts.meta["select"]
    assert len(ts) == 2 and sel["candidates"] == 3 and len(sel["chosen"]) == 2
    assert all(i % 2 == r for r, i in enumerate(sel["chosen"]))  # each start's own candidate (rows r, r + 2, r + 4)
    code, cap = run_cli(["sample", str(tiny_runs[0]), "--out", str(tmp_path / "b.npz"), "--n", "2", "--no-progress",
                         "--select", "0", "--obstacle", "sphere:0.3,0.4,0.5,0.05"], capsys)
    assert code == 2 and "--select must be a whole number from 1 to 64" in cap.err
