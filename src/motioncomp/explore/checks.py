"""What the explorer's status line says of a result: the drawn paths' digest, executability, clearance and how
far each sample ends from the goal."""

from __future__ import annotations

import hashlib

import numpy as np

from motioncomp.commands.scenes import ConstraintRequest, trajectory_clearance
from motioncomp.trajectories import TrajectorySet

GOAL_TOLERANCE_M = 0.01  # a sample is on task when it ends this close to the goal (compose's meta["constraints"]
# records the same tolerance as goal_tolerance; tests/test_explore_goal.py checks they agree)


def paths_digest(ts: TrajectorySet) -> str:
    """A short hash of the end-effector paths (what is drawn): equal paths give equal digests."""
    return hashlib.sha256(np.ascontiguousarray(ts.ee, dtype=np.float64).tobytes()).hexdigest()[:12]


def executability(ts: TrajectorySet, parents: list[TrajectorySet]) -> dict:
    """Samples inside the FR3's joint limits, mean jerk against the parents' (each policy alone), and the
    time-optimal duration (toppra, FR3 limits) of the first sample and of the first parent samples."""
    from motioncomp.metrics import joint_limit_violations, time_optimal_durations, trajectory_jerk

    jerk = float(trajectory_jerk(ts.q).mean())
    parent_jerk = float(np.mean([trajectory_jerk(p.q).mean() for p in parents]))
    return {"n": int(len(ts)), "inside_limits": int(len(ts) - joint_limit_violations(ts.q)["outside"]),
            "jerk_ratio": jerk / parent_jerk if parent_jerk > 0 else None,
            "duration_s": float(time_optimal_durations(ts.q, max_paths=1)[0]),
            "parent_durations_s": [float(time_optimal_durations(p.q, max_paths=1)[0]) for p in parents]}


def clearance_of(constraints: ConstraintRequest | None, q: np.ndarray) -> np.ndarray | None:
    """Each trajectory's smallest clearance (m, arm spheres to obstacles) in the constraints' scene, or None."""
    return None if constraints is None or constraints.scene.empty else trajectory_clearance(constraints.scene, q)


def goal_error_of(constraints: ConstraintRequest | None, ee: np.ndarray) -> np.ndarray | None:
    """How far (m) each end-effector path of ``ee`` (N, T, 3) ends from the constraints' goal, or None without one."""
    if constraints is None or constraints.goal is None:
        return None
    return np.linalg.norm(np.asarray(ee)[:, -1] - np.asarray(constraints.goal, dtype=np.float64), axis=1)


def on_task(goal_error: np.ndarray | None, tolerance: float = GOAL_TOLERANCE_M) -> int | None:
    """How many samples end within ``tolerance`` of the goal (None without a goal)."""
    return None if goal_error is None else int((np.asarray(goal_error) <= tolerance).sum())
