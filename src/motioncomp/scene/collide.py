"""Whether the arm's MuJoCo collision meshes touch a scene's obstacles, state by state (not the spheres)."""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from motioncomp.robot.fr3 import DOF, fr3_spec
from motioncomp.scene.mjmodel import BASE_LINKS, PREFIX, obstacle_contacts, scene_geoms, scene_model, self_contacts
from motioncomp.scene.shapes import Box, Scene, Sphere

PARK = (1000.0, 1000.0, 1000.0)  # where the probe geom not in use waits
PROBE_MAX = 0.3  # m: the largest radius or half extent a probe takes (its compiled size, the broad phase's bound)
SLOTS = 16  # probe spheres, and as many probe boxes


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

    def self_touching(self, state: np.ndarray) -> bool:
        """Whether the arm touches itself (two non-adjacent links' meshes) at the joint state (7,)."""
        if self.model is None:
            self.model = scene_model(Scene(), "fr3")
            self.data = mujoco.MjData(self.model)
        self.data.qpos[:DOF] = state
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        return self_contacts(self.model, self.data, self.geoms)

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
    """Scenes of spheres, boxes and a table against the arm's collision meshes in one model compiled once: up to
    :data:`SLOTS` probe spheres and boxes and a probe table on mocap bodies, placed and sized per scene (the narrow
    phase reads geom sizes from the model at each call; the bounds the broad phase uses stay those of the largest
    probe), so checking thousands of candidate scenes costs no recompilation (:class:`SceneChecker` compiles one
    model per scene and also takes capsules and larger shapes)."""

    def __init__(self):
        spec = fr3_spec("fr3")
        kinds = {"sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "box": mujoco.mjtGeom.mjGEOM_BOX}
        for kind, k in ((kind, k) for kind in kinds for k in range(SLOTS)):
            self._body(spec, f"probe_{kind}_{k}", kinds[kind], [PROBE_MAX] * 3)
        self._body(spec, "probe_table", mujoco.mjtGeom.mjGEOM_PLANE, [2.0, 2.0, 0.05])
        for link in BASE_LINKS:
            ex = spec.add_exclude()
            ex.bodyname1, ex.bodyname2 = "probe_table", link
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.geoms = scene_geoms(self.model)
        ids = {name: g for g, name in self.geoms.items()}
        self.slots = {kind: [ids[f"probe_{kind}_{k}"] for k in range(SLOTS)] for kind in kinds}
        self.table = ids["probe_table"]
        self.mocap = {g: int(self.model.body_mocapid[self.model.geom_bodyid[g]]) for g in ids.values()}

    @staticmethod
    def _body(spec, name: str, kind, size: list[float]) -> None:
        body = spec.worldbody.add_body()
        body.name, body.mocap, body.pos = name, True, list(PARK)
        g = body.add_geom()
        g.name, g.type, g.size, g.contype, g.conaffinity = PREFIX + name, kind, size, 1, 1

    def fits(self, scene: Scene) -> bool:
        """Whether the probes can hold ``scene``: spheres and boxes only, at most :data:`SLOTS` of each, none larger
        than :data:`PROBE_MAX`."""
        spheres = [o for o in scene.obstacles if isinstance(o, Sphere)]
        boxes = [o for o in scene.obstacles if isinstance(o, Box)]
        return (len(spheres) + len(boxes) == len(scene.obstacles) and len(spheres) <= SLOTS and len(boxes) <= SLOTS
                and all(o.radius <= PROBE_MAX for o in spheres) and all(max(o.half_extents) <= PROBE_MAX for o in boxes))

    def load(self, scene: Scene) -> None:
        """Place ``scene``'s obstacles and table on the probes (the others parked far away); it must :meth:`fits`."""
        free = {"sphere": list(self.slots["sphere"]), "box": list(self.slots["box"])}
        for g in self.mocap:
            self.data.mocap_pos[self.mocap[g]] = PARK
        for o in scene.obstacles:
            g = free["sphere" if isinstance(o, Sphere) else "box"].pop(0)
            self.data.mocap_pos[self.mocap[g]] = o.center
            self.data.mocap_quat[self.mocap[g]] = o.quat if isinstance(o, Box) else (1.0, 0.0, 0.0, 0.0)
            self.model.geom_size[g] = [o.radius, 0.0, 0.0] if isinstance(o, Sphere) else list(o.half_extents)
        self.data.mocap_pos[self.mocap[self.table]] = (0.0, 0.0, -PARK[2] if scene.table is None else scene.table)

    def _contact(self, state: np.ndarray) -> bool:
        self.data.qpos[:DOF] = state
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        return bool(obstacle_contacts(self.model, self.data, self.geoms))

    def touching(self, o, state: np.ndarray) -> bool:
        """Whether the obstacle ``o`` alone touches the arm's meshes at the joint state (7,)."""
        return bool(self.collides(Scene((o,), None), np.asarray(state)[None, None])[0])

    def collides(self, scene: Scene, q: np.ndarray) -> np.ndarray:
        """Per trajectory of q (N, T, 7): whether any state's arm touches ``scene`` (as :meth:`SceneChecker.collides`)."""
        if not self.fits(scene):
            return SceneChecker(scene).collides(q)
        self.load(scene)
        return np.array([any(self._contact(s) for s in path) for path in np.asarray(q, dtype=np.float64)], bool)
