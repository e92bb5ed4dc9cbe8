"""Scene families a user would recognise, beside the path and clutter scenes of :mod:`motioncomp.scene.generate`.

- ``shelf`` (Motion Planning Diffusion's TableShelf-like): a table below the path and a board standing in front of
  the goal, across the last stretch of the median path (60-80% of its arc length), 1.5-2.5 cm thick, 8-16 cm wide,
  6-12 cm tall, so the hand must pass over or around it to reach its end;
- ``field`` (MPD's Spheres3D-like): 5 to 15 spheres of radius 3-6 cm scattered over the path's bounding box grown by
  15 cm, the table below;
- ``wall``: a thin board (1-2 cm) across the middle of the path (40-60% of its arc length), 6-12 cm on a side.

Each draw keeps the rules of the path family: no obstacle touches the arm's meshes at q0, none comes within
``END_GAP`` of the path's start and end points, and (with ``q_end``) none touches the arm's spheres at the skill's
own end pose; :func:`motioncomp.scene.sets.scene_set` then keeps the scenes where at least half of the raw
draws collide.
"""

from __future__ import annotations

import numpy as np

from motioncomp.scene.generate import SPHERE_RADIUS, arc_point, ends_clear, free_at, table_below
from motioncomp.scene.shapes import Box, Scene, Sphere

SHELF_SPAN, WALL_SPAN = (0.6, 0.8), (0.4, 0.6)
FIELD_COUNT = (5, 15)
FIELD_MARGIN = 0.15


def _frame(path: np.ndarray, fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """The point at ``fraction`` of the path's arc length and the unit tangent there."""
    a, b = arc_point(path, max(fraction - 0.05, 0.0)), arc_point(path, min(fraction + 0.05, 1.0))
    t = b - a
    return arc_point(path, fraction), t / max(np.linalg.norm(t), 1e-9)


def _quat_from_x(axis: np.ndarray) -> tuple[float, float, float, float]:
    """The (w, x, y, z) rotation that turns the x axis onto the unit vector ``axis`` about z (a board stays upright)."""
    yaw = float(np.arctan2(axis[1], axis[0]))
    return (float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2)))


def board(rng: np.random.Generator, path: np.ndarray, span: tuple[float, float], thick: tuple[float, float],
          side: tuple[float, float], tall: tuple[float, float], name: str) -> Box:
    """An upright board across the path at a random fraction of ``span``, its thin side along the path's tangent."""
    centre, tangent = _frame(path, float(rng.uniform(*span)))
    half = (float(rng.uniform(*thick)) / 2, float(rng.uniform(*side)) / 2, float(rng.uniform(*tall)) / 2)
    return Box(tuple(centre), half, _quat_from_x(tangent), name=name)


def _accept(o, path: np.ndarray, q0: np.ndarray, q_end: np.ndarray | None) -> bool:
    return ends_clear(o, path) and (q_end is None or free_at(o, q_end, spheres=True)) and free_at(o, q0)


def _board_scene(rng: np.random.Generator, path: np.ndarray, q0: np.ndarray, q_end: np.ndarray | None, tries: int,
                 name: str, span: tuple[float, float], *sizes: tuple[float, float]) -> Scene:
    """A table and one :func:`board` (``sizes``: its thickness, width and height ranges) that passes the family's
    rules, or the table alone when none does in ``tries`` draws."""
    for _ in range(tries):
        o = board(rng, path, span, *sizes, name)
        if _accept(o, path, q0, q_end):
            return Scene((o,), table_below(path))
    return Scene((), table_below(path))


def shelf_scene(rng: np.random.Generator, path: np.ndarray, q0: np.ndarray, q_end: np.ndarray | None = None,
                tries: int = 50) -> Scene:
    """A table and a board in front of the goal (see the module docstring); no obstacle when none fits."""
    return _board_scene(rng, path, q0, q_end, tries, "shelf", SHELF_SPAN, (0.015, 0.025), (0.08, 0.16), (0.06, 0.12))


def wall_scene(rng: np.random.Generator, path: np.ndarray, q0: np.ndarray, q_end: np.ndarray | None = None,
               tries: int = 50) -> Scene:
    """A thin board across the middle of the path (see the module docstring); no obstacle when none fits."""
    return _board_scene(rng, path, q0, q_end, tries, "wall", WALL_SPAN, (0.01, 0.02), (0.06, 0.12), (0.06, 0.12))


def field_scene(rng: np.random.Generator, path: np.ndarray, q0: np.ndarray, q_end: np.ndarray | None = None,
                tries: int = 200) -> Scene:
    """5 to 15 spheres over the path's bounding box grown by :data:`FIELD_MARGIN` (see the module docstring)."""
    n, out = int(rng.integers(FIELD_COUNT[0], FIELD_COUNT[1] + 1)), []
    lo, hi = path.min(0) - FIELD_MARGIN, path.max(0) + FIELD_MARGIN
    for _ in range(tries):
        if len(out) == n:
            break
        o = Sphere(tuple(rng.uniform(lo, hi)), float(rng.uniform(*SPHERE_RADIUS)), name=f"sphere_{len(out)}")
        if _accept(o, path, q0, q_end):
            out.append(o)
    return Scene(tuple(out), table_below(path))


FAMILIES = {"shelf": shelf_scene, "field": field_scene, "wall": wall_scene}
