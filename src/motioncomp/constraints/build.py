"""Constraint experts from a scene and a goal, and the composition of a prior with them."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from motioncomp.constraints.costs import ClearanceCost, JointLimitCost, PointCost
from motioncomp.constraints.expert import DEFAULT_LEVELS, DEFAULT_STEP_SIZE, DEFAULT_STEPS, ConstraintExpert
from motioncomp.constraints.self_collision import SelfCollisionCost
from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.composition import Composition
from motioncomp.scene.shapes import Scene


def scene_constraints(like, scene: Scene | None = None, goal=None, *, margin: float = 0.02,
                      goal_tolerance: float = 0.01, via: tuple | None = None, joint_margin: float | None = None,
                      steps: int = DEFAULT_STEPS, step_size: float = DEFAULT_STEP_SIZE,
                      levels: float = DEFAULT_LEVELS, self_collision: bool = False) -> list[ConstraintExpert]:
    """The experts of a scene's obstacles and table, an end-effector ``goal`` (3,), a ``via`` point
    ((x, y, z), time fraction), a joint-limit margin (rad) and, with ``self_collision``, the self-collision of
    non-adjacent links, for policies like ``like``; those given only."""
    opts = dict(steps=steps, step_size=step_size, levels=levels)
    costs = []
    if scene is not None and not scene.empty:
        costs.append(ClearanceCost(scene, margin))
    if goal is not None:
        costs.append(PointCost(np.asarray(goal, dtype=np.float64), 1.0, goal_tolerance, "goal"))
    if via is not None:
        point, fraction = via
        costs.append(PointCost(point, fraction, goal_tolerance, "via"))
    if joint_margin is not None:
        costs.append(JointLimitCost(joint_margin))
    if self_collision:
        costs.append(SelfCollisionCost())
    return [ConstraintExpert(c, like, **opts) for c in costs]


def check_constraint_weights(weights: Sequence[float], n: int) -> list[float]:
    """``n`` finite weights >= 0 (one value is repeated for all), or a one-line error."""
    w = [float(v) for v in weights]
    if len(w) == 1:
        w = w * n
    if len(w) != n:
        raise MotioncompError(f"got {len(w)} constraint weights for {n} constraints")
    for v in w:
        if not math.isfinite(v) or v < 0:
            raise MotioncompError(f"--constraint-weight must be finite and >= 0, got {v:g} "
                                  "(a negated constraint is an attractor)")
    return w


def constrain(prior, constraints: Sequence[ConstraintExpert], weights: Sequence[float] = (1.0,), pin=None):
    """The product of ``prior`` (a policy or a composition) with the constraint experts at ``weights``
    (one for all, or one each), its end held by ``pin`` (an :class:`~motioncomp.sampling.pin.EndPin`, or None);
    the prior itself when there are neither constraints nor a pin."""
    if not constraints and pin is None:
        return prior
    w = check_constraint_weights(weights, len(constraints)) if constraints else []
    if isinstance(prior, Composition):  # flat, so the first expert is still the prior's first (a policy)
        return Composition([*prior.denoisers, *constraints], [*prior.weights, *w], mode="product", pin=pin)
    names = ["prior"] + [c.name for c in constraints]
    return Composition([prior, *constraints], [1.0, *w], mode="product", names=names, pin=pin)
