"""Scenes: the file format's round trip and one-line errors, the CLI strings, the MuJoCo model, the start check."""

import json

import mujoco
import numpy as np
import pytest

from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.kinematics import default_fk
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene import (Box, Capsule, Scene, Sphere, check_start, load_scene, obstacle_contacts,
                              parse_goal, parse_obstacle, save_scene, scene_from_args, scene_model)

SCENE = Scene((Sphere((0.5, 0.2, 0.4), 0.05, "ball"), Box((0.3, -0.3, 0.3), (0.05, 0.1, 0.02), (0.9, 0, 0, 0.3)),
               Capsule((-0.3, 0.3, 0.1), (-0.3, 0.3, 0.5), 0.03)), table=0.0)


def _write(tmp_path, d):
    p = tmp_path / "s.json"
    p.write_text(json.dumps(d))
    return p


def test_round_trip(tmp_path):
    save_scene(tmp_path / "s.json", SCENE)
    back = load_scene(tmp_path / "s.json")
    assert back == SCENE
    assert abs(np.linalg.norm(back.obstacles[1].quat) - 1) < 1e-12  # normalised on construction
    assert back.names() == ["ball", "box_1", "capsule_2"]


@pytest.mark.parametrize("obstacle,match", [
    ({"type": "cone", "center": [0, 0, 0]}, "unknown obstacle type 'cone'"),
    ({"type": "sphere", "center": [0, 0, 0], "radius": 0.1, "colour": "red"}, "unknown key.*'colour'"),
    ({"type": "sphere", "center": [0, 0, 0], "radius": -0.1}, "radius must be a finite positive"),
    ({"type": "box", "center": [0, 0, 0], "half_extents": [0.1, 0, 0.1]}, "half_extents must be a finite positive"),
    ({"type": "sphere", "center": [0, float("nan"), 0], "radius": 0.1}, "center must be finite"),
    ({"type": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1], "quat": [0, 0, 0, 0]}, "non-zero quaternion"),
    ({"type": "sphere", "center": [0, 0], "radius": 0.1}, "center must be 3 numbers"),
    ({"type": "capsule", "start": [0, 0, 0], "radius": 0.1}, "needs end"),
])
def test_bad_obstacles_fail_in_one_line(tmp_path, obstacle, match):
    p = _write(tmp_path, {"format": "motioncomp-scene", "version": 1, "obstacles": [obstacle]})
    with pytest.raises(MotioncompError, match=match) as e:
        load_scene(p)
    assert "\n" not in str(e.value) and "obstacle 0" in str(e.value)


@pytest.mark.parametrize("d,match", [
    ({"format": "motioncomp-scene", "version": 2}, "unsupported scene version 2"),
    ({"format": "other", "version": 1}, "'format' must be"),
    ({"format": "motioncomp-scene", "version": 1, "walls": []}, "unknown key.*'walls'"),
    ({"format": "motioncomp-scene", "version": 1, "table": 0.1}, "'table' must be"),
])
def test_bad_scene_files(tmp_path, d, match):
    with pytest.raises(MotioncompError, match=match):
        load_scene(_write(tmp_path, d))


def test_cli_strings():
    assert parse_obstacle("sphere:0.5,0,0.4,0.05") == Sphere((0.5, 0, 0.4), 0.05)
    assert parse_obstacle("box:0.5,0,0.4,0.1,0.2,0.3") == Box((0.5, 0, 0.4), (0.1, 0.2, 0.3))
    for bad, match in [("cone:1,2,3", "expected sphere"), ("sphere:1,2,3", "must be 4 numbers"),
                       ("sphere:1,2,3,nan", "finite"), ("box:0,0,0,1,1,-1", "positive"), ("sphere:1,2,x,3", "must be 4 numbers")]:
        with pytest.raises(MotioncompError, match=match):
            parse_obstacle(bad)
    np.testing.assert_allclose(parse_goal("0.5,0,0.4"), [0.5, 0, 0.4])
    with pytest.raises(MotioncompError, match=r"goal 1\.\d\d m from the shoulder, the FR3 reaches about 0\.8"):
        parse_goal("1.3,0,0.4")
    with pytest.raises(MotioncompError, match="finite"):
        parse_goal("nan,0,0.4")


def test_scene_from_args_merges(tmp_path):
    save_scene(tmp_path / "s.json", SCENE)
    s = scene_from_args(tmp_path / "s.json", ["sphere:0.1,0.1,0.9,0.02"], table=-0.1)
    assert len(s.obstacles) == 4 and s.table == -0.1 and s.obstacles[:3] == SCENE.obstacles


def test_model_has_the_obstacles_and_reports_contacts():
    ee = default_fk().ee(home_qpos())
    scene = Scene((Sphere(tuple(ee), 0.03, "at_hand"), Box((0.0, 0.6, 0.3), (0.05, 0.05, 0.05))), table=0.0)
    m = scene_model(scene)
    g = m.geom("scene:box_1")
    assert m.geom_type[g.id] == mujoco.mjtGeom.mjGEOM_BOX and np.allclose(m.geom_size[g.id], 0.05)
    d = mujoco.MjData(m)
    d.qpos[:7] = home_qpos()
    mujoco.mj_forward(m, d)
    assert obstacle_contacts(m, d) == ["at_hand"]  # the table at the base's height is no contact


def test_check_start():
    q0 = np.stack([home_qpos(), home_qpos()])
    check_start(SCENE, q0)  # far from the arm: passes
    ee = default_fk().ee(home_qpos())
    with pytest.raises(MotioncompError, match="obstacle 'box_0' already intersects the arm at the start state"):
        check_start(Scene((Box(tuple(ee), (0.02, 0.02, 0.02)),)), q0)
    with pytest.raises(MotioncompError, match="'table' already intersects"):
        check_start(Scene((), table=0.3), q0)
