"""Sets of seeded scenes, at most one per start, of any family (path, clutter, shelf, field, wall), each kept where
the skill's raw draws from that start behave as the family asks: at least half collide (path-like families) or none
does (clutter)."""

from __future__ import annotations

import numpy as np

from motioncomp.scene.collide import probe
from motioncomp.scene.families import FAMILIES
from motioncomp.scene.generate import MIN_PATH, ScenePlan, clutter_scene, median_path, path_scene
from motioncomp.scene.shapes import Scene


def _candidate(family: str, rng: np.random.Generator, path: np.ndarray, draws: np.ndarray, plan: ScenePlan,
               free_end: bool) -> Scene:
    """One candidate scene of ``family`` around the median ``path`` of one start's ``draws`` (D, T, 7)."""
    if family == "clutter":
        return clutter_scene(rng, path, draws[0, 0], plan)
    q_end = np.median(draws[:, -1], axis=0) if free_end else None
    if family == "path":
        return path_scene(rng, path, draws[0, 0], plan, q_end)
    return FAMILIES[family](rng, path, draws[0, 0], q_end)


def scene_set(draws: np.ndarray, ee: np.ndarray, family: str, n: int, seed: int,
              plan: ScenePlan = ScenePlan(), attempts: int = 5, free_end: bool = True,
              candidates: list[int] | None = None) -> tuple[list[int], list[Scene]]:
    """Up to ``n`` scenes, at most one per start, from raw draws (S, D, T, 7) with end-effector paths ee (S, D, T, 3).

    ``family`` ``path`` (or one of :data:`motioncomp.scene.families.FAMILIES`: shelf, field, wall): a scene kept when
    at least half of that start's draws touch it (MuJoCo meshes at the draws' states), its obstacles clear of the
    arm's spheres at the draws' median end pose when ``free_end`` (so the skill's own end stays reachable and task
    success is possible); ``clutter``: a :func:`clutter_scene` kept when none does. Each start gets up to
    ``attempts`` scenes (no path-like scene when its median path is shorter than :data:`MIN_PATH`); returns the
    chosen starts' indices and their scenes, in start order. ``candidates``, when given, receives the number of
    candidate scenes each kept scene cost (those drawn since the previous kept one).
    """
    if family not in ("path", "clutter", *FAMILIES):
        raise KeyError(family)
    rng = np.random.default_rng(seed)
    starts, scenes, drawn = [], [], 0
    for i in range(len(draws)):
        if len(scenes) == n:
            break
        path = median_path(ee[i])
        if family != "clutter" and np.linalg.norm(np.diff(path, axis=0), axis=1).sum() < MIN_PATH:
            continue
        for _ in range(attempts):
            s = _candidate(family, rng, path, draws[i], plan, free_end)
            drawn += 1
            if not s.obstacles:
                continue
            hit = probe().collides(s, draws[i]).mean()
            if (hit == 0.0) if family == "clutter" else (hit >= 0.5):
                starts.append(i)
                scenes.append(s)
                if candidates is not None:
                    candidates.append(drawn)
                drawn = 0
                break
    return starts, scenes
