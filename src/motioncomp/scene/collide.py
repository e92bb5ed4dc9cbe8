"""Whether the arm's MuJoCo collision meshes touch a scene's obstacles, state by state (not the spheres)."""

from __future__ import annotations

import mujoco
import numpy as np

from motioncomp.robot.fr3 import DOF
from motioncomp.scene.mjmodel import obstacle_contacts, scene_geoms, scene_model
from motioncomp.scene.shapes import Scene


class SceneChecker:
    """The FR3 (no floor) with ``scene``'s obstacles and table; answers contact queries at joint states."""

    def __init__(self, scene: Scene):
        self.scene = scene
        self.model = None if scene.empty else scene_model(scene, "fr3")
        self.data = None if self.model is None else mujoco.MjData(self.model)
        self.geoms = {} if self.model is None else scene_geoms(self.model)

    def touching(self, state: np.ndarray) -> list[str]:
        """Names of the obstacles the arm touches at the joint state (7,); empty when none."""
        if self.model is None:
            return []
        self.data.qpos[:DOF] = state
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        return obstacle_contacts(self.model, self.data, self.geoms)

    def first_contact(self, path: np.ndarray) -> int | None:
        """Index of the first state of ``path`` (T, 7) that touches an obstacle, or None."""
        for k, state in enumerate(path):
            if self.touching(state):
                return k
        return None

    def collides(self, q: np.ndarray) -> np.ndarray:
        """Per trajectory of q (N, T, 7): whether any of its states touches an obstacle."""
        return np.array([self.first_contact(path) is not None for path in np.asarray(q, dtype=np.float64)], bool)
