"""The Franka Research 3 model from MuJoCo Menagerie, and its fixed names.

The model is never copied into this project: ``mujoco_menagerie`` finds it, downloading it once
when online, or under ``MENAGERIE_ROOT`` offline (``MENAGERIE_ROOT=../shared/menagerie``).
"""

from __future__ import annotations

import functools
import os

import mujoco
import numpy as np

from motioncomp.runtime.errors import MotioncompError

ROBOT_NAME = "franka_fr3"
MODEL_ENTRY = "fr3"  # the bare arm, for kinematics and IK
SCENE_ENTRY = "scene"  # arm plus floor and lights, for rendering
EE_SITE = "attachment_site"
HOME_KEY = "home"
DOF = 7


def _load(entry: str, what: str = "model"):
    import mujoco_menagerie

    try:
        robot = mujoco_menagerie.get(ROBOT_NAME)
        return robot.spec(entry) if what == "spec" else robot.model(entry)
    except Exception as e:  # MenagerieError, DownloadError, network errors, ...
        root = os.environ.get("MENAGERIE_ROOT")
        where = f"MENAGERIE_ROOT={root}" if root else "MENAGERIE_ROOT is unset"
        raise MotioncompError(
            f"cannot load the FR3 model '{ROBOT_NAME}' ({where}): set MENAGERIE_ROOT to a folder "
            f"holding {ROBOT_NAME}/ (e.g. MENAGERIE_ROOT=../shared/menagerie) [{type(e).__name__}: {e}]"
        ) from None


@functools.lru_cache(maxsize=None)
def load_fr3(entry: str = MODEL_ENTRY) -> mujoco.MjModel:
    """The FR3 ``MjModel`` (cached; treat as read-only). ``entry`` is ``"fr3"`` or ``"scene"``."""
    return _load(entry)


def fr3_spec(entry: str = SCENE_ENTRY) -> mujoco.MjSpec:
    """A fresh, editable ``MjSpec`` of the FR3 (``"scene"``: arm plus floor and lights; ``"fr3"``: the bare arm)."""
    return _load(entry, "spec")


def home_qpos() -> np.ndarray:
    """The ``home`` keyframe's joint positions, (7,)."""
    model = load_fr3()
    return model.key(HOME_KEY).qpos[:DOF].copy()


def joint_limits() -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper joint limits, each (7,), in radians."""
    model = load_fr3()
    rng = model.jnt_range[:DOF]
    return rng[:, 0].copy(), rng[:, 1].copy()
