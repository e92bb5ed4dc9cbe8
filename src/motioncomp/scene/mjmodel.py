"""The FR3's MuJoCo model with a scene's obstacles added (MjSpec), and which robot geoms touch them.

Obstacles are geoms of one fixed body ``scene_obstacles``, the table a plane in a fixed body
``scene_table``, both children of the world, so the physics and the referee see them like the floor.
Geom names start with :data:`PREFIX`. The table ignores ``fr3_link0`` and ``fr3_link1``: the base stands on
it, and neither link can move toward it (joint 1 turns about the vertical).
"""

from __future__ import annotations

import mujoco
import numpy as np

from motioncomp.robot.fr3 import DOF, SCENE_ENTRY, fr3_spec
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.shapes import Box, Capsule, Scene, Sphere

PREFIX = "scene:"
OBSTACLE_BODY, TABLE_BODY = "scene_obstacles", "scene_table"
BASE_LINKS = ("fr3_link0", "fr3_link1")
TABLE_GEOM = PREFIX + "table"
RGBA = (0.85, 0.3, 0.2, 0.6)


def _add_obstacle(body, o, name: str) -> None:
    g = body.add_geom()
    g.name, g.rgba, g.contype, g.conaffinity = PREFIX + name, RGBA, 1, 1
    if isinstance(o, Sphere):
        g.type, g.size, g.pos = mujoco.mjtGeom.mjGEOM_SPHERE, [o.radius, 0, 0], list(o.center)
    elif isinstance(o, Box):
        g.type, g.size, g.pos, g.quat = mujoco.mjtGeom.mjGEOM_BOX, list(o.half_extents), list(o.center), list(o.quat)
    elif isinstance(o, Capsule):
        g.type, g.size = mujoco.mjtGeom.mjGEOM_CAPSULE, [o.radius, 0, 0]
        g.fromto = list(o.start) + list(o.end)


def scene_spec(scene: Scene, entry: str = SCENE_ENTRY) -> mujoco.MjSpec:
    """The menagerie FR3 ``entry`` (``"scene"``: with floor and lights) with ``scene``'s obstacles and table added."""
    spec = fr3_spec(entry)
    if scene.obstacles:
        body = spec.worldbody.add_body()
        body.name = OBSTACLE_BODY
        for o, name in zip(scene.obstacles, scene.names()):
            _add_obstacle(body, o, name)
    if scene.table is not None:
        body = spec.worldbody.add_body()
        body.name, body.pos = TABLE_BODY, [0.0, 0.0, scene.table]
        g = body.add_geom()
        g.name, g.type, g.size, g.rgba = TABLE_GEOM, mujoco.mjtGeom.mjGEOM_PLANE, [2.0, 2.0, 0.05], (0.6, 0.5, 0.4, 0.5)
        for link in BASE_LINKS:
            ex = spec.add_exclude()
            ex.bodyname1, ex.bodyname2 = TABLE_BODY, link
    return spec


def scene_model(scene: Scene, entry: str = SCENE_ENTRY) -> mujoco.MjModel:
    """The compiled model of :func:`scene_spec` (a new one per call; names must be unique)."""
    try:
        return scene_spec(scene, entry).compile()
    except ValueError as e:
        raise MotioncompError(f"cannot build the scene's MuJoCo model: {e}") from None


def scene_geoms(model: mujoco.MjModel) -> dict[int, str]:
    """Geom id -> obstacle name (without the prefix; ``table`` for the table) of a model from :func:`scene_model`."""
    out = {}
    for g in range(model.ngeom):
        name = model.geom(g).name
        if name.startswith(PREFIX):
            out[g] = name[len(PREFIX):]
    return out


def contact_pairs(data: mujoco.MjData) -> list[tuple[int, int]]:
    """The geom ids ``(geom1, geom2)`` of each of ``data``'s contacts.

    Read from the contact arrays: iterating ``data.contact[:ncon]`` builds a view per contact and cost 65 us a
    state even without contacts, 18 times MuJoCo's kinematics and collision of the FR3 scene together."""
    n = data.ncon
    if n == 0:
        return []
    return list(zip(data.contact.geom1[:n].tolist(), data.contact.geom2[:n].tolist()))


def obstacle_contacts(model: mujoco.MjModel, data: mujoco.MjData, geoms: dict[int, str] | None = None) -> list[str]:
    """Names of the obstacles that ``data``'s contacts show touching a robot geom (an empty list: none)."""
    geoms = scene_geoms(model) if geoms is None else geoms
    hit = []
    for a, b in contact_pairs(data):
        if (a in geoms) == (b in geoms):
            continue
        obstacle, other = (a, b) if a in geoms else (b, a)
        if model.geom_bodyid[other] != 0 and geoms[obstacle] not in hit:
            hit.append(geoms[obstacle])
    return hit


def check_start(scene: Scene, q0) -> None:
    """One-line error when an obstacle (or the table) already touches the arm's collision meshes at any q0 (N, 7)."""
    if scene.empty:
        return
    q0 = np.atleast_2d(np.asarray(q0, dtype=np.float64))
    if q0.ndim != 2 or q0.shape[1] != DOF or not np.all(np.isfinite(q0)):
        raise MotioncompError(f"q0 must be finite with shape (N, {DOF}), got {q0.shape}")
    model = scene_model(scene, "fr3")
    data, geoms = mujoco.MjData(model), scene_geoms(model)
    for i, q in enumerate(q0):
        data.qpos[:DOF] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        hit = obstacle_contacts(model, data, geoms)
        if hit:
            raise MotioncompError(f"obstacle '{hit[0]}' already intersects the arm at the start state "
                                  f"(q0 row {i}: {np.array2string(q, precision=3, separator=',')})")


def self_contacts(model: mujoco.MjModel, data: mujoco.MjData, geoms: dict[int, str] | None = None) -> bool:
    """Whether ``data``'s contacts include one between two robot bodies that are not parent and child (the scene's
    geoms and the world left out): the arm touching itself."""
    geoms = scene_geoms(model) if geoms is None else geoms
    for g1, g2 in contact_pairs(data):
        a, b = int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])
        if g1 in geoms or g2 in geoms or a == 0 or b == 0:
            continue
        if model.body_parentid[a] != b and model.body_parentid[b] != a:
            return True
    return False
