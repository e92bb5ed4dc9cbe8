"""Seeded scenes around a skill's path: obstacles on its median end-effector path, or clutter beside it.

``path_scene``: 1 to 3 obstacles (spheres of radius 3 to 6 cm, axis-aligned boxes of half-extent 2 to 5 cm,
each shrunk by steps of 0.8 while it touches the arm at the start or end pose, down to :data:`MIN_INNER`)
whose centres lie within ``offset`` of the median end-effector path between 30% and 80% of its arc length,
plus a table plane below the start. ``clutter_scene``: 4 to 8 such obstacles whose surfaces stay between
``gap`` and ``gap + 0.12`` m from every point of that path (near it, not on it). Neither checks collisions
with the arm along the path: the caller keeps the scenes it wants (e.g. where raw samples collide,
:class:`SceneChecker`); obstacles touching the arm's MuJoCo meshes at the start are redrawn. The median
path is the per-state coordinate median of the end-effector positions of several draws from the same start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motioncomp.scene.collide import probe
from motioncomp.scene.shapes import Box, Scene, Sphere

SPHERE_RADIUS = (0.03, 0.06)
BOX_HALF = (0.02, 0.05)
PATH_SPAN = (0.3, 0.8)  # fraction of the median path's arc length where path obstacles sit
END_GAP = 0.02  # an obstacle's surface stays this far from the path's start and end points
SHRINK = (1.0, 0.8, 0.64, 0.512, 0.4096)  # scales a drawn path obstacle tries before it is rejected
MIN_INNER = 0.015  # m: no path obstacle shrinks below this inner radius
MIN_PATH = 0.05  # m: a start whose median path is shorter gets no scene (the skill barely moves there)
TABLE_BELOW = 0.05  # the table sits this far below the lowest point of the median path (never above z = 0)


@dataclass(frozen=True)
class ScenePlan:
    """Sizes of the generated scenes: obstacle counts (inclusive), centre offset from the path, clutter gap."""

    path_count: tuple[int, int] = (1, 3)
    clutter_count: tuple[int, int] = (4, 8)
    offset: float = 0.02
    gap: float = 0.08
    tries: int = 200


def median_path(ee: np.ndarray) -> np.ndarray:
    """The per-state coordinate median (T, 3) of end-effector paths ee (D, T, 3) from one start."""
    return np.median(np.asarray(ee, dtype=np.float64), axis=0)


def arc_point(path: np.ndarray, fraction: float) -> np.ndarray:
    """The point at ``fraction`` of the arc length of the polyline ``path`` (T, 3)."""
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = fraction * s[-1]
    return np.array([np.interp(target, s, path[:, k]) for k in range(3)])


def _shape(rng: np.random.Generator, center: np.ndarray, name: str):
    if rng.random() < 0.5:
        return Sphere(tuple(center), float(rng.uniform(*SPHERE_RADIUS)), name=name)
    return Box(tuple(center), tuple(float(h) for h in rng.uniform(*BOX_HALF, size=3)), name=name)


def _scaled(o, factor: float):
    """The obstacle ``o`` with its radius or half-extents times ``factor``, about the same centre."""
    if isinstance(o, Sphere):
        return Sphere(o.center, o.radius * factor, name=o.name)
    return Box(o.center, tuple(h * factor for h in o.half_extents), name=o.name)


def _size(o) -> float:
    """The radius of a ball that contains the obstacle."""
    return o.radius if isinstance(o, Sphere) else float(np.linalg.norm(o.half_extents))


def _inner(o) -> float:
    """The radius of a ball the obstacle contains."""
    return o.radius if isinstance(o, Sphere) else float(min(o.half_extents))


def table_below(path: np.ndarray) -> float:
    """The table height of a scene around ``path`` (T, 3): :data:`TABLE_BELOW` under its lowest point, never above 0."""
    return float(min(0.0, path[:, 2].min() - TABLE_BELOW))


def free_at(o, q: np.ndarray, spheres: bool = False) -> bool:
    """Whether the arm's MuJoCo collision meshes (the referee's) clear the obstacle at q; with ``spheres``, whether
    the larger spheres that the guidance's cost uses (about 2.9 times the meshes' volume) do."""
    if spheres:
        import torch

        from motioncomp.scene.arm import min_clearance

        return float(min_clearance(Scene((o,), None), torch.as_tensor(q, dtype=torch.float64))) > 0.0
    return not probe().touching(o, np.asarray(q, dtype=np.float64))


def surface_distance(o, point: np.ndarray) -> float:
    """The distance from ``point`` (3,) to the obstacle's surface (negative inside): the arm's distance at r = 0."""
    import torch

    from motioncomp.scene.arm import obstacle_distance

    return float(obstacle_distance(o, torch.as_tensor(point, dtype=torch.float64), 0.0))


def ends_clear(o, path: np.ndarray) -> bool:
    """Whether the obstacle's surface stays :data:`END_GAP` from the path's start and end points."""
    return all(surface_distance(o, p) >= END_GAP for p in (path[0], path[-1]))


def path_scene(rng: np.random.Generator, path: np.ndarray, q0: np.ndarray, plan: ScenePlan = ScenePlan(),
               q_end: np.ndarray | None = None) -> Scene:
    """Obstacles within ``plan.offset`` of the median path ``path`` (T, 3), none touching the arm's meshes at ``q0``
    nor, where ``q_end`` is given, its spheres at ``q_end`` (the skill's own end pose stays reachable with the
    clearance the guidance asks for; at q0 the cost asks no more than the start has)."""
    n, out = int(rng.integers(plan.path_count[0], plan.path_count[1] + 1)), []
    for _ in range(plan.tries):
        if len(out) == n:
            break
        direction = rng.normal(size=3)
        centre = arc_point(path, rng.uniform(*PATH_SPAN)) + plan.offset * rng.random() * direction / np.linalg.norm(direction)
        drawn = _shape(rng, centre, f"obstacle_{len(out)}")
        # A short path leaves little room between the hand at its start and end poses: shrink before rejecting.
        for o in (_scaled(drawn, f) for f in SHRINK if _inner(drawn) * f >= MIN_INNER or f == 1.0):
            if ends_clear(o, path) and (q_end is None or free_at(o, q_end, spheres=True)) and free_at(o, q0):
                out.append(o)
                break
    return Scene(tuple(out), table_below(path))


def path_distance(path: np.ndarray, point: np.ndarray) -> float:
    """The distance from ``point`` (3,) to the polyline ``path`` (T, 3)."""
    a, b = path[:-1], path[1:]
    ab = b - a
    s = np.clip(np.einsum("ij,ij->i", point - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(a + s[:, None] * ab - point, axis=1).min())


def clutter_scene(rng: np.random.Generator, path: np.ndarray, q0: np.ndarray, plan: ScenePlan = ScenePlan()) -> Scene:
    """4 to 8 obstacles beside the median path ``path`` (T, 3): surfaces ``plan.gap`` to ``gap + 0.12`` m from it."""
    n, out = int(rng.integers(plan.clutter_count[0], plan.clutter_count[1] + 1)), []
    lo, hi = path.min(0) - 0.2, path.max(0) + 0.2
    for _ in range(plan.tries):
        if len(out) == n:
            break
        o = _shape(rng, rng.uniform(lo, hi), f"clutter_{len(out)}")
        d = path_distance(path, np.asarray(o.center))
        if plan.gap <= d - _size(o) and d - _inner(o) <= plan.gap + 0.12 and free_at(o, q0):
            out.append(o)
    return Scene(tuple(out), table_below(path))
