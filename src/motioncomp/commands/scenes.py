"""Constraints from the command line (``--scene``, ``--obstacle``, ``--table``, ``--goal``, ``--constraint-weight``)
and what a constrained sample records: the scene, each sample's minimum clearance and whether it collides."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene import Scene, check_start, parse_goal, scene_from_args, scene_to_dict


@dataclass(frozen=True)
class ConstraintRequest:
    """A scene (obstacles and table; may be empty), an end-effector goal (3,) or None, their weight (>= 0), and
    whether the self-collision of non-adjacent links is a constraint too."""

    scene: Scene
    goal: tuple[float, float, float] | None
    weight: float
    self_collision: bool = False

    def to_dict(self) -> dict:
        """What the output's metadata records of the request."""
        return {"scene": scene_to_dict(self.scene), "goal": None if self.goal is None else list(self.goal),
                "constraint_weight": self.weight, "self_collision": self.self_collision}


def constraint_request(scene_file: Path | None = None, obstacles: Sequence[str] = (), table: float | None = None,
                       goal: str | None = None, weight: float = 1.0, self_collision: bool = False
                       ) -> ConstraintRequest | None:
    """The checked request of the CLI's constraint flags (one-line errors), or None when none was given."""
    if not (isinstance(weight, (int, float)) and math.isfinite(weight) and weight >= 0):
        raise MotioncompError(f"--constraint-weight must be finite and >= 0, got {weight} "
                              "(a negated constraint is an attractor)")
    scene = scene_from_args(scene_file, obstacles, table)
    target = None if goal is None else tuple(float(v) for v in parse_goal(goal))
    if scene.empty and target is None and not self_collision:
        return None
    return ConstraintRequest(scene, target, float(weight), bool(self_collision))


def constrained(prior, policy, request: ConstraintRequest, q0: np.ndarray):
    """``prior`` (a policy or a composition of ``policy``'s family) times the request's constraint experts,
    after refusing a scene that already touches the arm at a start state q0 (N, 7)."""
    from motioncomp.constraints import constrain, scene_constraints

    check_start(request.scene, q0)
    experts = scene_constraints(policy, None if request.scene.empty else request.scene, request.goal,
                                self_collision=request.self_collision)
    return constrain(prior, experts, [request.weight])


def collisions(scene: Scene, q: np.ndarray) -> np.ndarray:
    """Per trajectory of q (N, T, 7): whether any state's arm (its collision meshes) touches an obstacle."""
    from motioncomp.scene.collide import SceneChecker

    return SceneChecker(scene).collides(q)


def trajectory_clearance(scene: Scene, q: np.ndarray) -> np.ndarray:
    """Each trajectory's smallest clearance (m, arm spheres to obstacles, over its states) of q (N, T, 7)."""
    import torch

    from motioncomp.scene.arm import min_clearance

    return min_clearance(scene, torch.as_tensor(q, dtype=torch.float64)).min(1).values.numpy()


def scene_record(request: ConstraintRequest, q: np.ndarray, goal_tolerance: float = 0.01) -> dict:
    """The request plus, per trajectory of q (N, T, 7), ``min_clearance`` (m, between the arm's spheres and the
    obstacles, a lower bound on the meshes'), ``collides`` (MuJoCo contacts at any state) and the goal error."""
    from motioncomp.robot.kinematics import default_fk

    out = request.to_dict()
    if not request.scene.empty:
        clear = trajectory_clearance(request.scene, q)
        hit = collisions(request.scene, q)
        out.update(min_clearance=[round(float(c), 6) for c in clear], collides=[bool(h) for h in hit],
                   collision_rate=float(hit.mean()))
    if request.goal is not None:
        err = np.linalg.norm(default_fk().ee(q[:, -1]) - np.asarray(request.goal), axis=1)
        out.update(goal_error=[round(float(e), 6) for e in err], goal_tolerance=goal_tolerance)
    return out


def request_from_meta(meta: dict) -> ConstraintRequest | None:
    """The request a trajectory set's ``meta["constraints"]`` records (the scene re-validated), or None."""
    from motioncomp.scene import scene_from_dict

    c = meta.get("constraints")
    if not isinstance(c, dict) or "scene" not in c:
        return None
    goal = c.get("goal")
    return ConstraintRequest(scene_from_dict(c["scene"], "the input's constraints.scene"),
                             None if goal is None else tuple(float(v) for v in goal), float(c.get("constraint_weight", 1.0)),
                             bool(c.get("self_collision", False)))


def scene_summary(meta: dict, q: np.ndarray) -> dict | None:
    """Collision rate, smallest and median minimum clearance (m), the referee's collision-free fraction (meshes at
    every 1 kHz state of the timed path, :mod:`motioncomp.execution.referee`) and median goal error (m) of the
    trajectories q (N, T, 7) in the scene their ``meta`` carries, recomputed from q; None when it carries none."""
    request = request_from_meta(meta)
    if request is None:
        return None
    rec = scene_record(request, q)
    out: dict = {"obstacles": len(request.scene.obstacles), "table": request.scene.table}
    if "min_clearance" in rec:
        clear = np.array(rec["min_clearance"])
        from motioncomp.execution.referee import referee_set

        free = referee_set([request.scene] * len(q), q)
        out.update(collision_rate=rec["collision_rate"], min_clearance_m=float(clear.min()),
                   median_min_clearance_m=float(np.median(clear)), referee_collision_free=float(free.mean()))
    if "goal_error" in rec:
        out["median_goal_error_m"] = float(np.median(rec["goal_error"]))
    return out


def format_scene_summary(name: str, s: dict) -> str:
    """One line of :func:`scene_summary` for the terminal."""
    parts = [f"{name}: in a scene of {s['obstacles']} obstacle(s)" + ("" if s["table"] is None else " and a table")]
    if "collision_rate" in s:
        parts.append(f"collision rate {s['collision_rate']:.1%}, min clearance {100 * s['min_clearance_m']:.1f} cm "
                     f"(median {100 * s['median_min_clearance_m']:.1f} cm), referee collision-free "
                     f"{s['referee_collision_free']:.1%} (meshes at 1 kHz)")
    if "median_goal_error_m" in s:
        parts.append(f"median goal error {100 * s['median_goal_error_m']:.1f} cm")
    return ", ".join(parts)
