"""The obstacle study's library: scene generation, the per-row scene cost, the referee, the methods, the metrics."""

import numpy as np
import pytest
import torch
from test_constraints import world  # noqa: F401  (module fixture)

from motioncomp.constraints import methods as m
from motioncomp.constraints.costs import ClearanceCost
from motioncomp.constraints.sceneset import SceneSetCost
from motioncomp.execution.referee import referee
from motioncomp.metrics.obstacles import mean_interval, ratio_interval, task_success
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.kinematics import default_fk
from motioncomp.robot.workspace import random_initial_states
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.arm import min_clearance
from motioncomp.scene import Box, Scene, Sphere
from motioncomp.scene.collide import SceneChecker
from motioncomp.scene.generate import (BOX_HALF, MIN_INNER, SPHERE_RADIUS, ScenePlan, arc_point, clutter_scene,
                                       path_distance, path_scene, surface_distance)

H = 16  # test_constraints' horizon


def _line(n=40):
    return np.linspace([0.3, -0.1, 0.4], [0.3, 0.3, 0.4], n)


@pytest.mark.slow
def test_path_scenes_sit_on_the_path_between_30_and_80_percent_and_repeat_from_the_seed():
    path, q0 = _line(), home_qpos()
    for seed in range(3):
        s = path_scene(np.random.default_rng(seed), path, q0)
        assert s == path_scene(np.random.default_rng(seed), path, q0)
        assert 1 <= len(s.obstacles) <= 3 and s.table is not None and s.table <= 0.0
        lo, hi = arc_point(path, 0.3), arc_point(path, 0.8)
        for o in s.obstacles:
            c = np.asarray(o.center)
            assert path_distance(path, c) <= 0.02 + 1e-9
            assert lo[1] - 0.02 - 1e-9 <= c[1] <= hi[1] + 0.02 + 1e-9  # the line runs along y
            if isinstance(o, Sphere):  # as drawn, or shrunk to fit beside the arm, never below MIN_INNER
                assert min(MIN_INNER, SPHERE_RADIUS[0]) - 1e-12 <= o.radius <= SPHERE_RADIUS[1]
            else:
                assert min(o.half_extents) >= min(MIN_INNER, BOX_HALF[0]) - 1e-12
                assert all(h <= BOX_HALF[1] for h in o.half_extents)
            assert not SceneChecker(Scene((o,))).touching(q0)


def test_path_scenes_keep_the_skills_end_pose_free_when_asked():
    """With ``q_end`` every obstacle clears the arm's spheres there (what the guidance asks) and its meshes at q0."""
    from motioncomp.scene.arm import min_clearance

    q0 = home_qpos()
    q = q0 + np.linspace(0, 1, 40)[:, None] * np.array([0.4, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0])
    path, q_end = default_fk().ee(q), q[-1]  # a 26 cm hand path whose end pose the arm reaches along it
    meshes_free = lambda s, q: not SceneChecker(Scene(s.obstacles)).touching(q)  # noqa: E731
    spheres_free = lambda s, q: float(min_clearance(Scene(s.obstacles), torch.as_tensor(q))) > 0  # noqa: E731
    kept = [path_scene(np.random.default_rng(seed), path, q0, q_end=q_end) for seed in range(4)]
    assert all(meshes_free(s, q0) and spheres_free(s, q_end) for s in kept)
    unchecked = [path_scene(np.random.default_rng(seed), path, q0) for seed in range(4)]
    assert any(not spheres_free(s, q_end) for s in unchecked)  # the check removes obstacles that would block q_end


def test_clutter_stays_beside_the_path():
    path, plan = _line(), ScenePlan()
    s = clutter_scene(np.random.default_rng(3), path, home_qpos(), plan)
    assert 4 <= len(s.obstacles) <= 8
    for o in s.obstacles:
        gaps = [surface_distance(o, p) for p in np.linspace(path[0], path[-1], 200)]
        assert min(gaps) >= plan.gap - 1e-9


def test_scene_set_cost_matches_the_single_scene_cost_row_by_row_under_any_row_order():
    rng = np.random.default_rng(0)
    q0 = random_initial_states(3, rng)
    scenes = [Scene((Sphere((0.4, 0.1, 0.4), 0.05), Box((0.3, -0.2, 0.5), (0.03, 0.04, 0.05))), 0.0),
              Scene((Sphere((0.5, 0.0, 0.3), 0.06),)),
              Scene((Box((0.3, 0.3, 0.3), (0.05, 0.05, 0.05), quat=(0.9, 0.1, 0.2, 0.3)),), -0.1)]
    q = torch.as_tensor(q0)[:, None] + 0.03 * torch.randn(3, 12, 7, generator=torch.Generator().manual_seed(0),
                                                          dtype=torch.float64).cumsum(1)
    q[:, 0] = torch.as_tensor(q0)
    perm = torch.tensor([2, 0, 1, 1])
    cost = SceneSetCost(scenes, q0, states=None)
    assert bool((cost.demand == cost.margin).all())  # every start clears its margin: the start cap is idle here
    got = cost(q[perm])
    want = torch.stack([ClearanceCost(scenes[i], states=None)(q[i:i + 1])[0] for i in perm])
    torch.testing.assert_close(got, want)
    assert (want > 0).any()  # some row violates its margin, so the comparison is not between zeros


def test_a_sphere_closer_than_the_margin_at_the_start_is_asked_to_come_no_closer():
    """The scene's ball is 1 cm from the arm's spheres at q0: staying put costs nothing, approaching it does."""
    q0 = home_qpos()
    hand = default_fk().ee(q0)
    ball = Sphere(tuple(hand + [0.0, 0.0, -0.2]), 0.05)
    near = float(min_clearance(Scene((ball,)), torch.as_tensor(q0)))
    ball = Sphere(ball.center, ball.radius + near - 0.01)  # grown until its surface is 1 cm from the spheres
    cost = SceneSetCost([Scene((ball,))], q0[None], states=None)
    still = torch.as_tensor(np.tile(q0, (1, 5, 1)))
    assert float(cost.demand.min()) == pytest.approx(0.01, abs=1e-9)
    assert float(cost(still)[0]) == 0.0
    assert float(cost.distances(still).min()) < cost.margin  # without the cap this path would cost
    down = still.clone()
    down[0, 1:, 3] -= torch.linspace(0.02, 0.1, 4, dtype=torch.float64)  # the elbow lowers the hand to the ball
    assert float(cost.distances(down).min()) < 0.01 and float(cost(down)[0]) > 0.0


def test_the_scene_sets_goal_term_is_the_hinge_of_the_end_point_error_in_cm():
    q0 = np.tile(home_qpos(), (2, 1))
    q0[1, 0] += 0.1  # rows are told apart by their start states
    end = default_fk().ee(q0)
    goals = np.stack([end[0] + [0.0, 0.0, 0.005], end[1] + [0.04, 0.0, 0.0]])  # 0.5 cm (inside 1 cm) and 4 cm away
    scenes = [Scene((Sphere((2.0, 2.0, 2.0), 0.01),))] * 2
    q = torch.as_tensor(np.tile(q0[:, None], (1, 5, 1)))
    plain, goal = SceneSetCost(scenes, q0, states=None), SceneSetCost(scenes, q0, states=None, goals=goals)
    torch.testing.assert_close(goal(q) - plain(q), torch.tensor([0.0, (4.0 - 1.0) ** 2], dtype=torch.float64))
    with pytest.raises(MotioncompError, match="one end-effector point"):
        SceneSetCost(scenes, q0, goals=goals[:1])


def _sweep():
    """Joint 1 from -0.6 to 0.6 rad in three states, and a 3 cm ball on the hand's arc at +0.3 rad."""
    q = np.tile(home_qpos(), (3, 1))
    q[:, 0] = [-0.6, 0.0, 0.6]
    mid = home_qpos().copy()
    mid[0] = 0.3
    return q, Scene((Sphere(tuple(default_fk().ee(mid)), 0.03),))


@pytest.mark.slow
def test_the_referee_finds_a_contact_between_the_paths_states():
    path, scene = _sweep()
    assert not SceneChecker(scene).collides(path[None])[0]  # the three states themselves miss the ball
    verdict = referee(scene, path)
    assert not verdict["collision_free"] and verdict["states"] > 100
    moved = Scene((Sphere(tuple(np.asarray(scene.obstacles[0].center) + [0, 0, 0.25]), 0.03),))
    assert referee(moved, path)["collision_free"]


@pytest.fixture(scope="module")
def two_scenes(world):  # noqa: F811
    """test_constraints' Gaussian prior through a 4 cm ball, as two scenes from home."""
    prior, scene, _ = world
    return prior, [scene] * 2, np.tile(home_qpos(), (2, 1))


def _clearance(scenes, q):
    return SceneSetCost(scenes, q[:, 0], states=None).distances(torch.as_tensor(q)).flatten(1).min(1).values


def test_every_method_returns_one_path_per_scene_and_the_guided_ones_clear_the_ball(two_scenes):
    prior, scenes, q0 = two_scenes
    raw = m.raw(prior, q0, torch.Generator().manual_seed(0))
    assert raw.q.shape == (2, H + 1, 7) and raw.cost_evals == 0
    assert (_clearance(scenes, raw.q) < 0).all()  # the prior goes through the ball
    for run in (m.constrained(prior, scenes, q0, torch.Generator().manual_seed(0), "ddpm"),
                m.mpd_guidance(prior, scenes, q0, torch.Generator().manual_seed(0)),
                m.trajectory_optimisation(prior.representation, raw.x, scenes, q0, iterations=100)):
        assert run.q.shape == raw.q.shape and run.cost_evals > 0
        np.testing.assert_allclose(run.q[:, 0], q0)
        assert (_clearance(scenes, run.q) > _clearance(scenes, raw.q)).all()


def test_rejection_takes_the_first_free_draw():
    path, scene = _sweep()
    free = path.copy()
    free[:, 0] = [-0.6, -0.65, -0.7]
    draws = np.stack([np.stack([path, free, path]), np.stack([path, path, path])])
    chosen, found = m.rejection(draws, [Scene((Sphere(tuple(default_fk().ee(path[1])), 0.03),))] * 2)
    np.testing.assert_array_equal(chosen[0], free)
    assert found.tolist() == [True, False]


def test_metrics_intervals_ratios_and_task_success():
    iv = mean_interval([1.0, 1.0, 0.0, 0.0], n_boot=200, seed=0)
    assert iv["value"] == 0.5 and 0.0 <= iv["low"] <= 0.5 <= iv["high"] <= 1.0
    r = ratio_interval([2.0, 4.0, 6.0], [1.0, 2.0, 3.0], n_boot=100)
    assert r["value"] == pytest.approx(2.0) and r["low"] == pytest.approx(2.0) and r["high"] == pytest.approx(2.0)
    q = np.tile(home_qpos(), (2, 3, 1))
    end = default_fk().ee(home_qpos())
    ok = task_success(q, np.stack([end + [0.019, 0, 0], end + [0.021, 0, 0]]), 0.02)
    assert ok.tolist() == [True, False]


def test_rrt_connect_plans_around_the_ball_and_skips_a_goal_inside_an_obstacle():
    pytest.importorskip("ompl")
    from motioncomp.constraints.planner import rrt_connect

    path, scene = _sweep()
    inside = Scene((Sphere(tuple(default_fk().ee(path[-1])), 0.05),))
    q, _, skipped, failed = rrt_connect([scene, inside], np.stack([path, path]), seconds=1.0)
    assert skipped.tolist() == [False, True] and not failed[0]
    np.testing.assert_allclose(q[0, [0, -1]], path[[0, -1]], atol=1e-9)
    assert not SceneChecker(scene).collides(q[:1])[0]  # every planned state clears the ball (the raw sweep hits it)
    assert not referee(scene, path)["collision_free"]


def test_the_probe_checker_agrees_with_a_compiled_scene_on_random_scenes_and_states():
    """One model, moved and resized probes: the same verdicts as a model compiled per scene (1-11 spheres and turned
    boxes, a table or none), and for single obstacles."""
    from motioncomp.scene.collide import ProbeChecker

    probe, rng = ProbeChecker(), np.random.default_rng(3)
    verdicts = []
    for i in range(24):
        obstacles = []
        for _ in range(int(rng.integers(1, 12))):
            c = tuple(rng.uniform([0.2, -0.3, 0.2], [0.7, 0.3, 0.8]))
            obstacles.append(Sphere(c, float(rng.uniform(0.03, 0.08))) if rng.random() < 0.5
                             else Box(c, tuple(rng.uniform(0.02, 0.06, 3)), tuple(rng.normal(size=4))))
        scene = Scene(tuple(obstacles), float(rng.uniform(-0.1, 0.3)) if i % 2 else None)
        q = home_qpos() + rng.normal(0.0, 0.3, (3, 4, 7))
        verdicts += list(zip(probe.collides(scene, q), SceneChecker(scene).collides(q)))
        state = q[0, 0]
        verdicts.append((probe.touching(obstacles[0], state), bool(SceneChecker(Scene(obstacles[:1])).touching(state))))
    assert all(a == b for a, b in verdicts)
    assert 5 <= sum(b for _, b in verdicts) <= len(verdicts) - 5  # both verdicts occur


def test_pinned_methods_end_at_the_joint_goal(two_scenes):
    prior, scenes, q0 = two_scenes
    raw = m.raw(prior, q0, torch.Generator().manual_seed(0))
    q_goal = raw.q[:, -1] + 0.01
    gen = lambda: torch.Generator().manual_seed(1)  # noqa: E731
    for run in (m.constrained(prior, scenes, q0, gen(), "ddpm", q_goal=q_goal),
                m.mpd_guidance(prior, scenes, q0, gen(), q_goal=q_goal),
                m.repair(prior, raw.x, scenes, q0, gen(), q_goal=q_goal),
                m.trajectory_optimisation(prior.representation, raw.x, scenes, q0, iterations=100, q_goal=q_goal)):
        np.testing.assert_allclose(run.q[:, -1], q_goal, atol=1e-5)
        np.testing.assert_allclose(run.q[:, 0], q0)
        assert (_clearance(scenes, run.q) > _clearance(scenes, raw.q)).all()


@pytest.mark.parametrize("family", ["shelf", "wall", "field"])
def test_the_recognisable_families_keep_their_shapes_and_the_paths_ends(family):
    """A board across the path (shelf: 60-80% of its arc, 1.5-2.5 cm thick; wall: 40-60%, 1-2 cm), or 5-15 balls over
    its box grown by 15 cm; start and end points 2 cm clear, the same scene from the same seed, the table below."""
    from motioncomp.scene.families import FAMILIES, FIELD_MARGIN

    path, q0 = _line(), home_qpos()
    for seed in range(3):
        s = FAMILIES[family](np.random.default_rng(seed), path, q0)
        assert s == FAMILIES[family](np.random.default_rng(seed), path, q0)
        assert s.obstacles and s.table is not None and s.table <= 0.0
        for o in s.obstacles:
            assert min(surface_distance(o, path[0]), surface_distance(o, path[-1])) >= 0.02
        if family == "field":
            assert 5 <= len(s.obstacles) <= 15
            lo, hi = path.min(0) - FIELD_MARGIN, path.max(0) + FIELD_MARGIN
            assert all(np.all(np.asarray(o.center) >= lo) and np.all(np.asarray(o.center) <= hi) for o in s.obstacles)
            continue
        (board,) = s.obstacles
        thick = 2 * min(board.half_extents)
        assert (0.015 <= thick <= 0.025) if family == "shelf" else (0.01 <= thick <= 0.02)
        span = (0.6, 0.8) if family == "shelf" else (0.4, 0.6)
        lo, hi = arc_point(path, span[0]), arc_point(path, span[1])
        y = board.center[1]  # the line runs along +y
        assert lo[1] - 1e-9 <= y <= hi[1] + 1e-9
        # the board's thin side lies along the path: its local x axis is the path's direction
        assert abs(abs(board.rotation()[:, 0] @ np.array([0.0, 1.0, 0.0])) - 1.0) < 1e-9


def test_median_ratios_are_not_dominated_by_one_scene():
    from motioncomp.metrics.obstacles import median_interval, median_ratio_interval

    num, den = [2.0, 4.0, 6.0, 1000.0, 8.0], [1.0, 2.0, 3.0, 1.0, 4.0]  # one scene with a 1000x detour
    assert median_ratio_interval(num, den, n_boot=200)["value"] == 2.0
    assert ratio_interval(num, den, n_boot=200)["value"] == pytest.approx(1020.0 / 11.0)
    iv = median_interval([1.0, 2.0, np.nan, 3.0], n_boot=200)
    assert iv["value"] == 2.0 and iv["n"] == 3 and 1.0 <= iv["low"] <= 2.0 <= iv["high"] <= 3.0


def test_a_short_path_gets_obstacles_shrunk_to_fit_beside_the_hand_at_its_start_and_end():
    """A 14 cm hand path (a base-joint swing) leaves no room for the drawn sizes between the start and end poses;
    shrunk ones fit, stay on the path and free at both poses, and none is below MIN_INNER."""
    from motioncomp.scene import generate as gen
    from motioncomp.scene.arm import min_clearance

    q0 = home_qpos()
    q = q0 + np.linspace(0, 1, 40)[:, None] * np.array([0.25, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    path = default_fk().ee(q)
    scenes = [path_scene(np.random.default_rng(seed), path, q0, q_end=q[-1]) for seed in range(4)]
    assert all(s.obstacles for s in scenes)
    for s in scenes:
        assert not SceneChecker(Scene(s.obstacles)).touching(q0)
        assert float(min_clearance(Scene(s.obstacles), torch.as_tensor(q[-1]))) > 0
        for o in s.obstacles:
            inner = o.radius if isinstance(o, Sphere) else min(o.half_extents)
            assert inner >= MIN_INNER - 1e-12 and path_distance(path, np.asarray(o.center)) <= 0.02 + 1e-9
    import unittest.mock

    with unittest.mock.patch.object(gen, "SHRINK", (1.0,)):  # without shrinking: nothing fits
        assert not any(path_scene(np.random.default_rng(seed), path, q0, q_end=q[-1]).obstacles for seed in range(4))
