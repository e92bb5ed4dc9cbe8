"""A scene's obstacles and table drawn into the path plots' axes: the 3-D view and the xy, xz, yz projections.

Every obstacle is convex, so its projection onto a plane is the convex hull of its projected surface points and
its 3-D view the hull of those points (one polygon collection per obstacle); spheres project to circles. The
table is a shaded band below its height in the xz and yz projections and a square in the 3-D view.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.patches import Circle, Polygon
from scipy.spatial import ConvexHull

from motioncomp.scene.shapes import Box, Capsule, Obstacle, Scene, Sphere

COLOUR = "tab:red"
TABLE_COLOUR = "0.6"
_AXIS = {"x": 0, "y": 1, "z": 2}


def _ball(center, radius: float, k: int = 12) -> np.ndarray:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 2 * k, endpoint=False), np.linspace(0, np.pi, k))
    pts = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], -1).reshape(-1, 3)
    return np.asarray(center) + radius * pts


def surface_points(o: Obstacle) -> np.ndarray:
    """Points (K, 3) on the surface of ``o`` whose convex hull is ``o`` (a box: its corners; round parts sampled)."""
    if isinstance(o, Box):
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        return np.asarray(o.center) + (signs * np.asarray(o.half_extents)) @ o.rotation().T
    if isinstance(o, Capsule):
        return np.concatenate([_ball(o.start, o.radius), _ball(o.end, o.radius)])
    return _ball(o.center, o.radius)


def outline(o: Obstacle, a: str, b: str) -> np.ndarray:
    """The outline (K, 2) of ``o`` projected onto the plane of axes ``a`` and ``b``, counter-clockwise."""
    pts = surface_points(o)[:, [_AXIS[a], _AXIS[b]]]
    return pts[ConvexHull(pts).vertices]


def draw_scene(axes: Sequence, scene: Scene, limits: np.ndarray, alpha: float = 0.35) -> None:
    """Draw ``scene``'s obstacles and table into ``axes`` = (3-D axes, xy, xz, yz) on the plot's ``limits`` (3, 2)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    ax3d, *ax2d = axes
    for o in scene.obstacles:
        for ax, (a, b) in zip(ax2d, (("x", "y"), ("x", "z"), ("y", "z"))):
            if isinstance(o, Sphere):
                centre = (o.center[_AXIS[a]], o.center[_AXIS[b]])
                ax.add_patch(Circle(centre, o.radius, color=COLOUR, alpha=alpha, lw=0))
            else:
                ax.add_patch(Polygon(outline(o, a, b), closed=True, color=COLOUR, alpha=alpha, lw=0))
        pts = surface_points(o)
        hull = ConvexHull(pts)
        ax3d.add_collection3d(Poly3DCollection(pts[hull.simplices], color=COLOUR, alpha=alpha, lw=0))
    if scene.table is not None:
        h = scene.table
        for ax in ax2d[1:]:
            ax.axhspan(min(limits[2, 0], h), h, color=TABLE_COLOUR, alpha=alpha, lw=0)
        (x0, x1), (y0, y1) = limits[0], limits[1]
        square = [[(x0, y0, h), (x1, y0, h), (x1, y1, h), (x0, y1, h)]]
        ax3d.add_collection3d(Poly3DCollection(square, color=TABLE_COLOUR, alpha=alpha, lw=0))


def scene_of(meta: dict) -> Scene | None:
    """The scene a trajectory file's meta records (``meta["constraints"]["scene"]``), or None."""
    from motioncomp.scene.files import scene_from_dict

    recorded = (meta.get("constraints") or {}).get("scene")
    if not recorded:
        return None
    scene = scene_from_dict(recorded, "the input's constraints.scene")
    return None if scene.empty else scene
