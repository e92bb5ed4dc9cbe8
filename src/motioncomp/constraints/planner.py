"""A classical planner for the obstacle study: OMPL's RRT-Connect in joint space, MuJoCo collision checking.

From q0 to a goal joint state (the raw skill's final state), inside the FR3's joint limits, with a state valid
when the arm's collision meshes touch no obstacle (:class:`~motioncomp.scene.collide.SceneChecker`); then
OMPL's path simplification, and the path resampled to ``states`` states evenly spaced in joint-space arc
length (toppra times it downstream, as every method's path). Needs the ``ompl`` package (PyPI 2.x).
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from motioncomp.robot.fr3 import DOF, joint_limits
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.collide import SceneChecker
from motioncomp.scene.shapes import Scene

RESOLUTION = 0.002  # OMPL's state validity checking resolution, a fraction of the space's extent


def resample(waypoints: np.ndarray, states: int) -> np.ndarray:
    """``states`` points (states, dof) evenly spaced in arc length along the polyline ``waypoints`` (K, dof)."""
    seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], states)
    return np.stack([np.interp(t, s, waypoints[:, j]) for j in range(waypoints.shape[1])], axis=1)


def _setup(checker: SceneChecker, seed: int):
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        raise MotioncompError("the OMPL planner needs the ompl package (pip install ompl)") from None
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed)
    lo, hi = joint_limits()
    space = ob.RealVectorStateSpace(DOF)
    bounds = ob.RealVectorBounds(DOF)
    for j in range(DOF):
        bounds.setLow(j, float(lo[j]))
        bounds.setHigh(j, float(hi[j]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: not checker.touching(np.array([s[j] for j in range(DOF)])))
    # Motions are checked every 0.2% of the joint box's extent (about 0.016 rad) instead of OMPL's 1%, which lets
    # a path cut through a 3 cm obstacle between checks.
    ss.getSpaceInformation().setStateValidityCheckingResolution(RESOLUTION)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    return space, ss


def plan_path(scene: Scene, start: np.ndarray, goal: np.ndarray, states: int, seconds: float = 1.0,
              seed: int = 0) -> np.ndarray | None:
    """A collision-free path (states, 7) from ``start`` to ``goal`` in ``scene``, or None when none was found
    within ``seconds`` of planning."""
    checker = SceneChecker(scene)
    space, ss = _setup(checker, seed)
    a, b = space.allocState(), space.allocState()
    for j in range(DOF):
        a[j], b[j] = float(start[j]), float(goal[j])
    ss.setStartAndGoalStates(a, b)
    if not ss.solve(seconds) or not ss.haveExactSolutionPath():
        return None
    ss.simplifySolution()
    p = ss.getSolutionPath()
    way = np.array([[p.getState(i)[j] for j in range(DOF)] for i in range(p.getStateCount())])
    return resample(way, states)


def rrt_connect(scenes: Sequence[Scene], q_raw: np.ndarray, seconds: float = 1.0, seed: int = 0):
    """Per scene i, a planned path from q_raw[i]'s first to its last state; returns the paths (N, T, 7), wall
    seconds, ``skipped`` (the goal itself touches an obstacle) and ``failed`` (no path found: the raw path is
    kept in its place)."""
    t0 = time.perf_counter()
    out, skipped, failed = [], [], []
    for i, (s, path) in enumerate(zip(scenes, q_raw)):
        blocked = bool(SceneChecker(s).touching(path[-1]))
        planned = None if blocked else plan_path(s, path[0], path[-1], len(path), seconds, seed + i)
        out.append(path if planned is None else planned)
        skipped.append(blocked)
        failed.append(planned is None and not blocked)
    return np.stack(out), time.perf_counter() - t0, np.array(skipped), np.array(failed)
