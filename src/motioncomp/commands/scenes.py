"""Constraints from the command line (``--scene``, ``--obstacle``, ``--table``, ``--goal``, ``--end``,
``--constraint-weight``) and what a constrained sample records: the scene, each sample's minimum clearance,
whether it collides, where its end was pinned and how far it ends from the goal."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.values import parse_numbers, warn
from motioncomp.scene import Scene, check_start, scene_from_args, scene_to_dict

MAX_SELECT = 64  # candidates per start

@dataclass(frozen=True)
class ConstraintRequest:
    """A scene (obstacles and table; may be empty), an end-effector goal (3,) or None with an optional rotation
    (9 numbers, row-major), their weight (>= 0), whether the self-collision of non-adjacent links is a constraint
    too, and where samples end (``end``: auto, keep or free; :mod:`motioncomp.constraints.ends`)."""

    scene: Scene
    goal: tuple[float, float, float] | None
    weight: float
    self_collision: bool = False
    end: str = "auto"
    goal_rotation: tuple[float, ...] | None = None
    select: int = 1  # candidates per start; the best is kept (motioncomp.constraints.ends.best_of)

    def to_dict(self) -> dict:
        """What the output's metadata records of the request."""
        return {"scene": scene_to_dict(self.scene), "goal": None if self.goal is None else list(self.goal),
                "goal_rotation": None if self.goal_rotation is None else list(self.goal_rotation),
                "constraint_weight": self.weight, "self_collision": self.self_collision, "end": self.end,
                "select": self.select}

    def pose(self):
        """The goal as a :class:`~motioncomp.constraints.goals.GoalPose`, or None."""
        from motioncomp.constraints.goals import GoalPose

        if self.goal is None:
            return None
        rot = None if self.goal_rotation is None else np.reshape(self.goal_rotation, (3, 3))
        return GoalPose(np.asarray(self.goal, dtype=np.float64), rot)


def constraint_request(scene_file: Path | None = None, obstacles: Sequence[str] = (), table: float | None = None,
                       goal: str | None = None, weight: float = 1.0, self_collision: bool = False,
                       end: str = "auto", select: int = 1) -> ConstraintRequest | None:
    """The checked request of the CLI's constraint flags (one-line errors), or None when none was given.

    ``goal``: ``x,y,z``, ``x,y,z,roll,pitch,yaw`` or ``x,y,z,qw,qx,qy,qz`` (m, rad; base frame); refused below the
    floor or the table and inside an obstacle."""
    from motioncomp.constraints.ends import END_MODES
    from motioncomp.constraints.goals import check_goal_point, goal_pose

    if not (isinstance(weight, (int, float)) and math.isfinite(weight) and weight >= 0):
        raise MotioncompError(f"--constraint-weight must be finite and >= 0, got {weight} "
                              "(a negated constraint is an attractor)")
    if end not in END_MODES:
        raise MotioncompError(f"unknown --end '{end}' (valid: {', '.join(END_MODES)})")
    if isinstance(select, bool) or not isinstance(select, int) or not 1 <= select <= MAX_SELECT:
        raise MotioncompError(f"--select must be a whole number from 1 to {MAX_SELECT}, got {select!r}")
    scene = scene_from_args(scene_file, obstacles, table)
    pose = None if goal is None else goal_pose(parse_numbers(goal, ",", "--goal"))
    if pose is not None:
        check_goal_point(scene, pose.position)
    if scene.empty and pose is None and not self_collision:
        if select != 1:
            raise MotioncompError("--select chooses among constrained candidates: give a scene, an obstacle or a goal")
        return None
    return ConstraintRequest(scene, None if pose is None else tuple(float(v) for v in pose.position), float(weight),
                             bool(self_collision), end,
                             None if pose is None or pose.rotation is None else tuple(pose.rotation.ravel().tolist()),
                             select)


def candidate_starts(q0: np.ndarray, request: ConstraintRequest | None) -> np.ndarray:
    """The starts to sample: q0 (n, 7) itself, or ``request.select`` copies of it (``np.tile``'s order)."""
    return q0 if request is None or request.select == 1 else np.tile(q0, (request.select, 1))


def keep_best(ts, request: ConstraintRequest | None):
    """The trajectory set of :func:`candidate_starts`' samples reduced to the best candidate per start
    (:func:`motioncomp.constraints.ends.best_of`), recording ``meta["select"]``; ``ts`` itself without selection."""
    if request is None or request.select == 1:
        return ts
    from motioncomp.constraints.ends import best_of

    pick, cost = best_of(request.scene, ts.q, request.select)
    out = ts.subset(pick)
    out.meta["select"] = {"candidates": request.select, "chosen": pick.tolist(), "cost": np.round(cost, 6).tolist()}
    return out


def constrained(prior, policy, request: ConstraintRequest, q0: np.ndarray, seed: int = 0, sampler: str = "ddpm"):
    """``prior`` (a policy or a composition of ``policy``'s family) times the request's constraint experts, with its
    end pinned as ``request.end`` says for ``sampler`` (:func:`motioncomp.constraints.ends.plan_end`, raw pass seeded
    by ``seed``), after refusing a scene that already touches the arm at a start state q0 (N, 7). Returns the
    denoiser and what the output records of the end."""
    from motioncomp.constraints import constrain, scene_constraints
    from motioncomp.constraints.ends import plan_end

    check_start(request.scene, q0)
    pin, end = plan_end(prior, policy.representation, q0, request.scene, request.pose(), request.end, seed, sampler)
    experts = scene_constraints(policy, None if request.scene.empty else request.scene,
                                request.goal if pin is None else None, self_collision=request.self_collision)
    return constrain(prior, experts, [request.weight], pin=pin), end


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


def constrained_record(request: ConstraintRequest, q: np.ndarray, end: dict) -> dict:
    """:func:`scene_record` of freshly sampled q (N, T, 7) plus the ``end`` it was pinned to, warning on stderr when
    samples end farther from the goal than its tolerance (with the numbers)."""
    rec = scene_record(request, q) | {"end_pin": end}
    if "goal_error" in rec:
        err, tol = np.asarray(rec["goal_error"]), rec["goal_tolerance"]
        if (far := err > tol).any():
            warn(f"{int(far.sum())} of {len(err)} samples end more than {100 * tol:.0f} cm from the goal "
                 f"(median {100 * float(np.median(err)):.1f} cm, worst {100 * float(err.max()):.1f} cm)")
    if end.get("left_free"):
        warn(f"{end['left_free']} of {len(q)} samples' own ends touch an obstacle and no clear IK solution was found "
             "for them: their ends were left free")
    return rec


def request_from_meta(meta: dict) -> ConstraintRequest | None:
    """The request a trajectory set's ``meta["constraints"]`` records (the scene re-validated), or None."""
    from motioncomp.scene import scene_from_dict

    c = meta.get("constraints")
    if not isinstance(c, dict) or "scene" not in c:
        return None
    goal = c.get("goal")
    rot = c.get("goal_rotation")
    return ConstraintRequest(scene_from_dict(c["scene"], "the input's constraints.scene"),
                             None if goal is None else tuple(float(v) for v in goal), float(c.get("constraint_weight", 1.0)),
                             bool(c.get("self_collision", False)), str(c.get("end", "free")),
                             None if rot is None else tuple(float(v) for v in rot), int(c.get("select", 1)))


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
