"""Where a constrained sample ends: pinned to an IK goal, kept at the unconstrained skill's own end, or free.

``end="keep"`` (``auto`` with a scene and no goal): a cheap raw pass of the prior (:data:`RAW_SAMPLER` with
:data:`RAW_STEPS` levels) from the same starts gives each sample the end state the skill would reach without
the obstacles; that state becomes its joint goal, moved to the nearest configuration with clearance only where
it touches an obstacle (:func:`~motioncomp.constraints.goals.keep_ends`). With an end-effector goal pose (``auto`` or ``keep``), the
goal is solved by IK near those raw ends (:func:`~motioncomp.constraints.goals.solve_goal`). Either way the
joint goals are pinned (:mod:`motioncomp.sampling.pin`), and the guidance acts on the interior only.
``end="free"`` pins nothing: a goal pose then only guides the last state, as before pinning existed.

:func:`best_of` keeps, per start, the best of several constrained candidates (``--select K``; Motion Planning
Diffusion counts a scene solved when one of its samples is collision-free).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import torch

from motioncomp.constraints.goals import GoalPose, keep_ends, solve_goal
from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.pin import END_ROWS, EndPin, end_pin
from motioncomp.sampling.samplers import sample
from motioncomp.scene.shapes import Scene

EndMode = Literal["auto", "keep", "free"]
END_MODES = ("auto", "keep", "free")
RAW_SAMPLER, RAW_STEPS = "ddim", 10
RAW_SEED_OFFSET = 7919  # the raw pass draws its own noise, so the constrained draw's noise is unchanged


def resolve_end(mode: str, scene: Scene, pose: GoalPose | None, representation, sampler: str = "ddpm") -> str:
    """``keep``, ``goal`` or ``free``: what ``mode`` means for this scene, goal, representation and sampler (``auto``
    is ``free`` where the representation or the sampler cannot pin; ``keep`` is then an error)."""
    from motioncomp.sampling.registry import get_sampler

    if mode not in END_MODES:
        raise MotioncompError(f"unknown --end '{mode}' (valid: {', '.join(END_MODES)})")
    if mode == "free" or (pose is None and not scene.obstacles):
        return "free"
    why = (f"a {representation.kind} policy" if representation.kind not in END_ROWS
           else None if get_sampler(sampler).pins else f"the {sampler} sampler")
    if why is not None:
        if mode == "keep":
            raise MotioncompError(f"{why} cannot pin the end (--end keep); use --end free")
        return "free"
    return "goal" if pose is not None else "keep"


def raw_ends(prior, representation, q0: np.ndarray, seed: int) -> np.ndarray:
    """The final joint state (N, 7) of one unconstrained draw of ``prior`` per start of q0 (N, 7)."""
    gen = torch.Generator().manual_seed(int(seed) + RAW_SEED_OFFSET)
    obs = torch.as_tensor(q0, dtype=torch.float32)
    x = sample(prior, len(q0), obs=obs, sampler=RAW_SAMPLER, steps=RAW_STEPS, generator=gen)
    return representation.decode(x.double().cpu(), torch.as_tensor(q0, dtype=torch.float64))[:, -1].numpy()


def plan_end(prior, representation, q0: np.ndarray, scene: Scene, pose: GoalPose | None, mode: str = "auto",
             seed: int = 0, sampler: str = "ddpm") -> tuple[EndPin | None, dict]:
    """The end pin of samples of ``prior`` from q0 (N, 7) in ``scene`` under ``sampler`` (None for a free end) and what
    the output records of it: the resolved mode, the joint goals, and how many ends were moved or left free."""
    end = resolve_end(mode, scene, pose, representation, sampler)
    if end == "free":
        return None, {"end": "free"}
    q0 = np.asarray(q0, dtype=np.float64)
    ends = raw_ends(prior, representation, q0, seed)
    if end == "goal":
        goals, active = solve_goal(pose, scene, ends), np.ones(len(q0), dtype=bool)
        moved = int(len(q0))
    else:
        goals, active = keep_ends(scene, ends)
        moved = int((np.abs(goals - ends).max(1) > 0).sum())
    info = {"end": end, "raw": f"{RAW_SAMPLER}-{RAW_STEPS}", "pinned_rows": END_ROWS[representation.kind],
            "moved_off_obstacles" if end == "keep" else "solved_by_ik": moved,
            "left_free": int((~active).sum()), "q_goal": np.round(goals, 6).tolist()}
    return end_pin(representation, goals, q0, active=active), info


def best_of(scene: Scene, q: np.ndarray, k: int, margin: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """Per start, the index of the best of its ``k`` candidates in q (n·k, T, 7), candidates of start i at rows
    i, i + n, ..., i + (k−1)·n (``np.tile``'s order): collision-free first (MuJoCo meshes), then the lowest clearance
    cost (arm spheres, the table included). Returns the chosen rows (n,) and their costs (n,)."""
    from motioncomp.constraints.costs import ClearanceCost
    from motioncomp.scene.collide import SceneChecker

    if k < 1 or len(q) % k:
        raise MotioncompError(f"--select {k} does not divide the {len(q)} candidates")
    n = len(q) // k
    if scene.empty:
        return np.arange(n), np.zeros(n)
    cost = ClearanceCost(scene, margin)(torch.as_tensor(q, dtype=torch.float64)).numpy()
    key = SceneChecker(scene).collides(q).astype(np.float64) * (1.0 + cost.max()) + cost  # any collision ranks last
    rows = np.arange(n)[:, None] + n * np.arange(k)[None]
    pick = rows[np.arange(n), key[rows].argmin(1)]
    return pick, cost[pick]
