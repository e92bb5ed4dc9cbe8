"""Whether the arm's MuJoCo collision meshes touch a scene's obstacles, state by state (not the spheres)."""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from motioncomp.robot.fr3 import DOF, fr3_spec
from motioncomp.scene.mjmodel import PREFIX, obstacle_contacts, scene_geoms, scene_model
from motioncomp.scene.shapes import Box, Scene, Sphere

PARK = (1000.0, 1000.0, 1000.0)  # where the probe geom not in use waits
PROBE_MAX = 0.3  # m: the largest radius or half extent a probe takes (its compiled size, the broad phase's bound)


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


@functools.lru_cache(maxsize=1)
def probe() -> "ProbeChecker":
    """The process's one :class:`ProbeChecker` (compiled on first use)."""
    return ProbeChecker()


class ProbeChecker:
    """One obstacle at a time against the arm's collision meshes, in a model compiled once: a probe sphere and box
    on mocap bodies, placed and sized per query (the narrow phase reads geom sizes from the model at each call;
    the bounds the broad phase uses stay those of the largest probe), so testing thousands of candidate obstacles
    costs no recompilation (:class:`SceneChecker` compiles per scene)."""

    def __init__(self):
        spec = fr3_spec("fr3")
        for name, kind in (("probe_sphere", mujoco.mjtGeom.mjGEOM_SPHERE), ("probe_box", mujoco.mjtGeom.mjGEOM_BOX)):
            body = spec.worldbody.add_body()
            body.name, body.mocap, body.pos = name, True, list(PARK)
            g = body.add_geom()
            g.name, g.type, g.size, g.contype, g.conaffinity = PREFIX + name, kind, [PROBE_MAX] * 3, 1, 1
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.geoms = scene_geoms(self.model)
        ids = {name: g for g, name in self.geoms.items()}
        self.sphere, self.box = ids["probe_sphere"], ids["probe_box"]
        self.mocap = {g: int(self.model.body_mocapid[self.model.geom_bodyid[g]]) for g in (self.sphere, self.box)}

    def _place(self, o) -> None:
        use, park = (self.sphere, self.box) if isinstance(o, Sphere) else (self.box, self.sphere)
        size = [o.radius, 0.0, 0.0] if isinstance(o, Sphere) else list(o.half_extents)
        self.data.mocap_pos[self.mocap[park]] = PARK
        self.data.mocap_pos[self.mocap[use]] = o.center
        self.data.mocap_quat[self.mocap[use]] = o.quat if isinstance(o, Box) else (1.0, 0.0, 0.0, 0.0)
        self.model.geom_size[use] = size

    def touching(self, o, state: np.ndarray) -> bool:
        """Whether the obstacle ``o`` touches the arm's meshes at the joint state (7,) (a capsule, or a shape larger
        than the probes, through a :class:`SceneChecker` of its own)."""
        size = o.radius if isinstance(o, Sphere) else max(o.half_extents) if isinstance(o, Box) else np.inf
        if size > PROBE_MAX:
            return bool(SceneChecker(Scene((o,), None)).touching(state))
        self._place(o)
        self.data.qpos[:DOF] = state
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        return bool(obstacle_contacts(self.model, self.data, self.geoms))
