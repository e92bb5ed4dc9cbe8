"""The independent collision referee: MuJoCo's own collision meshes at every state of the timed path.

Each path is time-parameterised exactly as ``execute`` commands it (toppra at the FR3's limits, jerk-limited,
at the 1 kHz control period, :func:`motioncomp.execution.reference.reference`) and every state of that stream
is checked for contact between the arm's collision meshes and the scene's obstacles and table. This is not the
sphere model the constraint gradients use, so a method cannot pass by fitting the spheres.
"""

from __future__ import annotations

import numpy as np

from motioncomp.execution.controller import CONTROL_DT
from motioncomp.execution.reference import reference
from motioncomp.robot.limits import JointLimits, fr3_limits
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.collide import SceneChecker
from motioncomp.scene.shapes import Scene


def referee(scene: Scene, path: np.ndarray, limits: JointLimits | None = None, dt: float = CONTROL_DT,
            checker: SceneChecker | None = None) -> dict:
    """``collision_free`` (bool; False when the path has no timing), ``states`` checked, ``first_contact_s``
    (seconds into the motion, None when free) and ``duration_s`` (of the timed stream; NaN without a timing)
    of one path (L+1, 7) in ``scene``."""
    try:
        ref, _ = reference(np.asarray(path, dtype=np.float64), limits or fr3_limits(), 1.0, dt)
    except MotioncompError as e:
        return {"collision_free": False, "states": 0, "first_contact_s": None, "duration_s": float("nan"),
                "untimed": str(e)}
    return referee_stream(scene, ref.q, dt, checker)


def referee_stream(scene: Scene, stream: np.ndarray, dt: float = CONTROL_DT, checker: SceneChecker | None = None) -> dict:
    """:func:`referee` of a command stream (K, 7) already timed at ``dt`` (e.g. ``execute``'s ``q_cmd``)."""
    checker = SceneChecker(scene) if checker is None else checker
    k = checker.first_contact(stream)
    return {"collision_free": k is None, "states": len(stream), "first_contact_s": None if k is None else k * dt,
            "duration_s": (len(stream) - 1) * dt}


def referee_set(scenes: list[Scene], q: np.ndarray, limits: JointLimits | None = None) -> np.ndarray:
    """Per path of q (N, L+1, 7), path i in ``scenes[i]``: whether the referee finds it collision-free."""
    if len(scenes) != len(q):
        raise MotioncompError(f"got {len(scenes)} scenes for {len(q)} paths")
    return np.array([referee(s, p, limits)["collision_free"] for s, p in zip(scenes, q)], dtype=bool)
