"""``execute --scene``: a known trajectory that hits a known box is an obstacle collision; 2 cm above it, none."""

import mujoco
import numpy as np
import pytest

from motioncomp.execution import execute_trajectories
from motioncomp.robot.fr3 import home_qpos
from motioncomp.scene import Box, Scene, scene_model
from motioncomp.scene.mjmodel import scene_geoms

L = 24
HALF = (0.06, 0.06, 0.02)


def _path() -> np.ndarray:
    """Joint 1 turns 0.5 rad from home: the hand sweeps an arc at constant height."""
    s = np.linspace(0.0, 1.0, L + 1)[:, None]
    return home_qpos() + s * np.array([0.5, 0, 0, 0, 0, 0, 0])


def _gap(q: np.ndarray, z: float) -> float:
    """Smallest distance between the arm's geoms and the box at height z over the path's states."""
    centre = (0.55 * np.cos(0.25), 0.55 * np.sin(0.25), z)
    m = scene_model(Scene((Box(centre, HALF),)), "fr3")
    d = mujoco.MjData(m)
    box = next(iter(scene_geoms(m)))
    robot = [g for g in range(m.ngeom) if m.geom_bodyid[g] > 0 and g != box and m.geom_contype[g]]
    best = np.inf
    for state in q:
        d.qpos[:7] = state
        mujoco.mj_kinematics(m, d)
        best = min(best, min(mujoco.mj_geomDistance(m, d, box, g, 0.5, None) for g in robot))
    return best


def _box_height_at_gap(q, gap: float) -> float:
    lo, hi = 0.3, 1.2  # the box below the hand's height / well above the arm
    for _ in range(30):  # bisection: the gap grows with the height above the arm
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _gap(q, mid) < gap else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.fixture(scope="module")
def heights():
    q = _path()
    z = _box_height_at_gap(q, 0.02)
    assert abs(_gap(q, z) - 0.02) < 1e-4
    return q, z


def test_a_box_on_the_path_is_an_obstacle_collision_and_2cm_away_is_not(heights):
    q, z = heights
    centre = lambda z: (0.55 * np.cos(0.25), 0.55 * np.sin(0.25), z)  # noqa: E731
    hit = execute_trajectories(q[None], scene=Scene((Box(centre(z - 0.04), HALF),)))
    miss = execute_trajectories(q[None], scene=Scene((Box(centre(z), HALF),)))
    assert hit.records["obstacle_collision"][0] and "obstacle_collision" in hit.records["reasons"][0]
    assert not hit.records["self_collision"][0] and not hit.records["floor_collision"][0]
    assert not miss.records["obstacle_collision"][0], miss.records["reasons"][0]
    assert miss.records["track_max"][0] < 0.005  # the simulated arm stays on the commanded path
