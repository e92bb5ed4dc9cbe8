"""The explorer's goal marker: "add goal" at the samples' median end, its gizmo's release re-solves the IK goal and
resamples ("on task n/n"), refused goals show their error and keep the samples shown, and the printed command
reproduces the samples pinned to the goal."""

import shlex
from types import SimpleNamespace

import numpy as np
import pytest

from explore_runs import run_printed_command, tiny_runs  # noqa: F401 (fixture)
from motioncomp.commands.scenes import ConstraintRequest
from motioncomp.explore.checks import GOAL_TOLERANCE_M, goal_error_of, on_task
from motioncomp.explore.engine import Engine, Request
from motioncomp.explore.goal import goal_arguments, goal_numbers_of, median_end, placed_goal, with_goal_numbers
from motioncomp.explore.screenshot import free_port
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.kinematics import default_fk
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene import Scene, Sphere

WEIGHTS = (1.0, 0.0)
TARGET = tuple(float(v) for v in default_fk().ee(home_qpos()) + np.array([0.0, 0.03, -0.03]))  # reachable, 4 cm off


def test_goal_numbers_round_trip_and_refusals_are_one_line():
    c = placed_goal(ConstraintRequest(Scene(), None, 1.0), (0.4, 0.1, 0.5, 0.0, 0.0, np.pi / 2))
    assert c.goal == (0.4, 0.1, 0.5) and np.allclose(np.reshape(c.goal_rotation, (3, 3)) @ [1, 0, 0], [0, 1, 0])
    again, numbers = with_goal_numbers(c)  # the quaternion it prints gives the same rotation ...
    np.testing.assert_allclose(again.goal_rotation, c.goal_rotation, atol=1e-12)
    assert placed_goal(c, numbers) == again and numbers == goal_numbers_of(c)  # ... and parses to it exactly
    assert with_goal_numbers(None) == (None, None)
    assert goal_arguments(placed_goal(c, (-0.1, 0.2, 0.3)), (-0.1, 0.2, 0.3)) == ["--goal=-0.1,0.2,0.3"]
    ball = ConstraintRequest(Scene((Sphere((0.45, 0.0, 0.5), 0.05),)), None, 1.0, end="keep", self_collision=True)
    assert goal_arguments(ball) == ["--end", "keep", "--self-collision"]
    for numbers, match in [((0.4, 0.0, -0.05), "not above the floor"), ((0.45, 0.0, 0.51), "inside obstacle")]:
        with pytest.raises(MotioncompError, match=match):
            placed_goal(ball, numbers)
    ee = np.zeros((3, 4, 3))
    ee[:, -1] = [[0, 0, 1], [0, 0, 2], [0, 5, 3]]
    assert median_end(ee).tolist() == [0, 0, 2]
    err = goal_error_of(ConstraintRequest(Scene(), (0.0, 0.0, 2.0), 1.0), ee)
    assert err.tolist() == [1.0, 0.0, pytest.approx(np.hypot(5, 1))] and on_task(err) == 1 and on_task(None) is None


@pytest.mark.slow  # about 5 s on the loaded 2-core box (a server and five compositions with IK goals)
def test_dragging_the_goal_marker_resolves_the_goal_and_refused_goals_keep_the_samples(tiny_runs, tmp_path):  # noqa: F811
    from motioncomp.explore.server import start_explorer

    server, app = start_explorer(tiny_runs, port=free_port(), weights=WEIGHTS, save_dir=tmp_path)
    try:
        view = app.goal_view
        assert view.control is None and view.add_button.visible and "on task" not in app.status.content
        assert app.add_goal() and app.worker.wait_idle(120)  # at the samples' median end
        assert not view.add_button.visible and app.result.request.constraints.goal is not None
        view.control.position = TARGET  # where a drag takes the gizmo; its events, as viser passes them:
        view.on_gizmo(SimpleNamespace(phase="update"))  # while dragging: nothing is resampled
        assert app.worker.wait_idle(120) and app.result.request.constraints.goal != pytest.approx(TARGET)
        view.on_gizmo(SimpleNamespace(phase="end"))  # the release: the IK goal re-solved there, resampled
        assert app.worker.wait_idle(120)
        shown, n = app.result, app.result.request.n
        assert shown.request.constraints.goal == pytest.approx(TARGET) and shown.request.goal_numbers == TARGET
        ends = default_fk().ee(shown.composed.q[:, -1])
        assert (np.linalg.norm(ends - TARGET, axis=1) <= GOAL_TOLERANCE_M).all()
        assert f"on task {n}/{n}" in app.status.content
        for where, match in [((0.4, 0.0, -0.05), "not above the floor"),  # refused before sampling
                             ((0.02, 0.0, 0.05), "puts the arm into itself")]:  # refused by the IK, in the worker
            view.control.position = where
            view.on_gizmo(SimpleNamespace(phase="end"))
            assert app.worker.wait_idle(120)
            assert match in app.status.content and f"on task {n}/{n}" in app.status.content  # the samples stay
            assert app.result is shown and tuple(view.control.position) == pytest.approx(TARGET)  # marker back
        app.submit()  # the next request has the goal the samples were pinned to, not the refused one
        assert app.worker.wait_idle(120) and app.result.digest == shown.digest
    finally:
        app.close()
        server.stop()


def test_the_saved_command_reproduces_samples_pinned_to_the_goal(tiny_runs, tmp_path, capsys):  # noqa: F811
    engine = Engine(tiny_runs)
    numbers = TARGET[:2] + (TARGET[2] + 0.01,)
    c = placed_goal(ConstraintRequest(Scene(), None, 1.0), numbers)
    req = Request(weights=WEIGHTS, n=3, seed=1, constraints=c, goal_numbers=numbers)
    shown = engine.compose(req)
    assert on_task(shown.goal_error) == 3
    argv = shlex.split(engine.save(req, tmp_path / "saved.npz"))
    assert f"--goal={','.join(map(repr, numbers))}" in argv
    again = run_printed_command(argv, tmp_path / "again.npz", capsys)
    assert np.array_equal(again.q, shown.composed.q)
    assert again.meta["constraints"]["goal_tolerance"] == GOAL_TOLERANCE_M  # "on task" means what compose records


def test_explore_goal_places_the_marker_at_start(tiny_runs, tmp_path):  # noqa: F811
    from motioncomp.commands.scenes import constraint_request
    from motioncomp.explore.server import start_explorer

    goal = ",".join(repr(v) for v in TARGET)
    server, app = start_explorer(tiny_runs, port=free_port(), weights=WEIGHTS, save_dir=tmp_path,
                                 constraints=constraint_request(goal=goal))
    try:
        view, n = app.goal_view, app.result.request.n
        assert tuple(view.control.position) == pytest.approx(TARGET) and not view.add_button.visible
        assert app.result.request.goal_numbers == TARGET and f"on task {n}/{n}" in app.status.content
        assert f"--goal={goal}" in app.engine.command(app.result.request, tmp_path / "c.npz")
    finally:
        app.close()
        server.stop()
