"""Scenes and goals from command-line strings: ``sphere:X,Y,Z,R``, ``box:X,Y,Z,HX,HY,HZ``, ``--table Z``, ``x,y,z``.

Metres in the FR3 base frame; boxes from the command line are axis-aligned (the scene file allows orientation).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.files import load_scene
from motioncomp.scene.shapes import Box, Obstacle, Scene, Sphere, vec

REACH_M = 0.855  # the FR3's maximum reach from the shoulder (Franka datasheet)
SHOULDER_Z = 0.333  # m: height of joint 2 above the base


def _numbers(text: str, n: int, what: str) -> list[float]:
    return list(vec(text.split(","), what, n))


def parse_obstacle(text: str) -> Obstacle:
    """``sphere:X,Y,Z,R`` or ``box:X,Y,Z,HX,HY,HZ`` (m, base frame) as an obstacle, or a one-line error."""
    kind, sep, rest = text.partition(":")
    what = f"--obstacle {text!r}"
    if not sep or kind not in ("sphere", "box"):
        raise MotioncompError(f"{what}: expected sphere:X,Y,Z,R or box:X,Y,Z,HX,HY,HZ")
    vals = _numbers(rest, 4 if kind == "sphere" else 6, what)
    try:
        return Sphere(tuple(vals[:3]), vals[3]) if kind == "sphere" else Box(tuple(vals[:3]), tuple(vals[3:]))
    except MotioncompError as e:
        raise MotioncompError(f"{what}: {e}") from None


def parse_goal(text: str | Sequence[float]) -> np.ndarray:
    """An end-effector goal ``x,y,z`` (m, base frame) as (3,) float64; refuses one beyond the FR3's reach."""
    vals = _numbers(text, 3, f"--goal {text!r}") if isinstance(text, str) else list(map(float, text))
    goal = np.array(vals, dtype=np.float64)
    if goal.shape != (3,) or not np.all(np.isfinite(goal)):
        raise MotioncompError(f"goal must be 3 finite numbers, got {vals}")
    dist = float(np.linalg.norm(goal - np.array([0.0, 0.0, SHOULDER_Z])))
    if dist > REACH_M:
        raise MotioncompError(f"goal {dist:.2f} m from the shoulder, the FR3 reaches about {REACH_M:.2f} m")
    return goal


def scene_from_args(scene_file: str | Path | None = None, obstacles: Sequence[str] = (),
                    table: float | None = None) -> Scene:
    """The scene of ``--scene FILE``, plus the ``--obstacle`` strings, with ``--table Z`` replacing its table."""
    base = load_scene(scene_file) if scene_file is not None else Scene()
    extra = Scene(tuple(parse_obstacle(o) for o in obstacles), None)
    if table is not None and not math.isfinite(float(table)):
        raise MotioncompError(f"--table must be a finite height (m), got {table}")
    out = base.merged(extra)
    return out if table is None else Scene(out.obstacles, float(table))
