"""The scene's obstacles in the explorer: shapes under transform gizmos, a size control each, and the table.

Each obstacle is drawn under its own transform control (viser's ``add_transform_controls``) placed at the
obstacle's pose (:func:`pose_of`: a box's centre and orientation, a capsule's midpoint with local z along its
axis, a sphere's centre). Releasing a gizmo (its ``on_update`` event of phase ``"end"``) or changing a size number moves or resizes the
obstacle (:func:`moved`, :func:`resized`) and calls ``on_change``, which resamples; :meth:`SceneView.move` and
:meth:`SceneView.resize` do the same from code (what tests drive).
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from motioncomp.scene.shapes import Box, Capsule, Obstacle, Scene, Sphere

OBSTACLE_COLOR = (217, 77, 51)
TABLE_COLOR = (150, 150, 150)
SIZE_RANGE = (0.005, 0.5)  # m: the size numbers' range
TABLE_SIDE = 1.6  # m: the drawn table square (the plane itself is unbounded)


def _rotate(wxyz, v) -> np.ndarray:
    out = np.empty(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, dtype=np.float64), np.asarray(wxyz, dtype=np.float64))
    return out


def pose_of(o: Obstacle) -> tuple[np.ndarray, np.ndarray]:
    """The gizmo pose (position (3,), wxyz (4,)) of obstacle ``o``."""
    if isinstance(o, Box):
        return np.array(o.center), np.array(o.quat)
    if isinstance(o, Capsule):
        a, b = np.array(o.start), np.array(o.end)
        quat = np.empty(4)
        mujoco.mju_quatZ2Vec(quat, b - a)
        return (a + b) / 2, quat
    return np.array(o.center), np.array([1.0, 0.0, 0.0, 0.0])


def moved(o: Obstacle, position, wxyz) -> Obstacle:
    """``o`` with its gizmo at ``position`` turned to ``wxyz`` (a sphere ignores the rotation)."""
    p = tuple(float(v) for v in position)
    if isinstance(o, Box):
        return Box(p, o.half_extents, tuple(float(v) for v in wxyz), o.name)
    if isinstance(o, Capsule):
        half = 0.5 * float(np.linalg.norm(np.subtract(o.end, o.start)))
        axis = _rotate(wxyz, (0.0, 0.0, half))
        return Capsule(tuple(np.add(p, -axis)), tuple(np.add(p, axis)), o.radius, o.name)
    return Sphere(p, o.radius, o.name)


def size_of(o: Obstacle) -> float:
    """The size a GUI number shows: the radius (sphere, capsule) or the largest half-extent (box)."""
    return float(max(o.half_extents)) if isinstance(o, Box) else float(o.radius)


def resized(o: Obstacle, size: float) -> Obstacle:
    """``o`` with :func:`size_of` equal to ``size`` (a box scaled evenly, so its proportions stay)."""
    if isinstance(o, Box):
        scale = size / max(o.half_extents)
        return Box(o.center, tuple(h * scale for h in o.half_extents), o.quat, o.name)
    if isinstance(o, Capsule):
        return Capsule(o.start, o.end, size, o.name)
    return Sphere(o.center, size, o.name)


def draw_shape(server, name: str, o: Obstacle) -> None:
    """The shape of ``o`` in the frame of its gizmo (see :func:`pose_of`), replacing any earlier one at ``name``."""
    kw = {"color": OBSTACLE_COLOR, "opacity": 0.6, "cast_shadow": False, "receive_shadow": False}
    scene = server.scene
    if isinstance(o, Box):
        scene.add_box(f"{name}/shape", dimensions=tuple(2 * h for h in o.half_extents), **kw)
    elif isinstance(o, Capsule):
        half = 0.5 * float(np.linalg.norm(np.subtract(o.end, o.start)))
        scene.add_cylinder(f"{name}/shape", radius=o.radius, height=2 * half, **kw)  # viser: along local z
        for k, z in enumerate((-half, half)):
            scene.add_icosphere(f"{name}/cap{k}", radius=o.radius, position=(0, 0, z), **kw)
    else:
        scene.add_icosphere(f"{name}/shape", radius=o.radius, **kw)


class SceneView:
    """A scene's obstacles as draggable, resizable shapes, plus its table (the goal: :mod:`motioncomp.explore.goal`)."""

    def __init__(self, server, scene: Scene, on_change: Callable[[], None], root: str = "/scene"):
        self.server, self.root, self.on_change = server, root, on_change
        self.obstacles, self.table = list(scene.obstacles), scene.table
        self.names = scene.names()
        self.controls, self.sizes = [], []
        for i, o in enumerate(self.obstacles):
            position, wxyz = pose_of(o)
            control = server.scene.add_transform_controls(f"{root}/obstacle{i}", scale=0.15, position=position,
                                                          wxyz=wxyz, depth_test=False)
            control.on_update(lambda event, i=i: self.on_gizmo(i, event))
            self.controls.append(control)
            draw_shape(server, f"{root}/obstacle{i}", o)
        with server.gui.add_folder("Scene"):
            for i, o in enumerate(self.obstacles):
                size = server.gui.add_number(f"size {self.names[i]}"[:28], initial_value=round(size_of(o), 4),
                                             min=SIZE_RANGE[0], max=SIZE_RANGE[1], step=0.005)
                size.on_update(lambda _, i=i: self.resize(i, float(self.sizes[i].value)))
                self.sizes.append(size)
        if self.table is not None:
            server.scene.add_box(f"{root}/table", color=TABLE_COLOR, dimensions=(TABLE_SIDE, TABLE_SIDE, 0.002),
                                 position=(0.3, 0.0, self.table - 0.001), opacity=0.5, cast_shadow=False)

    def scene(self) -> Scene:
        """The scene as the gizmos and size numbers have it now."""
        return Scene(tuple(self.obstacles), self.table)

    def on_gizmo(self, i: int, event) -> None:
        """Obstacle ``i``'s gizmo moved: on its release (``event.phase == "end"``) take its pose and resample;
        the drag's other phases only move the gizmo."""
        if getattr(event, "phase", "end") == "end":
            c = self.controls[i]
            self.move(i, np.asarray(c.position), np.asarray(c.wxyz))

    def move(self, i: int, position, wxyz=None) -> None:
        """Put obstacle ``i``'s gizmo at ``position`` (turned to ``wxyz``, default: as it is) and resample."""
        if wxyz is None:
            wxyz = pose_of(self.obstacles[i])[1]
        self.obstacles[i] = moved(self.obstacles[i], position, wxyz)
        self.controls[i].position, self.controls[i].wxyz = tuple(position), tuple(wxyz)
        self.on_change()

    def resize(self, i: int, size: float) -> None:
        """Give obstacle ``i`` the size ``size`` (:func:`size_of`), redraw it and resample."""
        size = min(max(float(size), SIZE_RANGE[0]), SIZE_RANGE[1])
        self.obstacles[i] = resized(self.obstacles[i], size)
        draw_shape(self.server, f"{self.root}/obstacle{i}", self.obstacles[i])
        if abs(float(self.sizes[i].value) - size) > 1e-12:
            self.sizes[i].value = size  # its on_update calls resize again, which then changes nothing
        self.on_change()
