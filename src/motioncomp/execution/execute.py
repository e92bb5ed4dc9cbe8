"""Execute a set of joint trajectories in MuJoCo physics: timing, simulation, checks, records, summary."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from motioncomp.errors import MotioncompError
from motioncomp.execution.checks import check_rollout
from motioncomp.execution.controller import CONTROL_DT, ImpedanceController, physics_model
from motioncomp.execution.reference import reference
from motioncomp.execution.simulate import SETTLE_S, simulate
from motioncomp.robot.fr3 import DOF
from motioncomp.robot.limits import JointLimits, fr3_limits

SCALARS = ("duration", "track_max", "track_mean", "self_collision", "floor_collision", "limit_margin",
           "path_margin", "torque_ratio", "saturation", "peak_jerk", "raw_peak_jerk", "executable")


@dataclass
class ExecutionResult:
    """Records of N executed trajectories: ``records`` maps each name in ``SCALARS`` to an (N,) array,
    plus ``peak_torque`` (N, 7) and ``reasons`` (N,) strings ("; "-joined, empty when executable);
    ``q_cmd`` and ``q_sim`` (N, T, 7) are the commanded and simulated joint streams at ``dt``, each
    padded after ``length`` steps with its last state; ``wall_s`` is the physics loops' wall time."""

    records: dict[str, np.ndarray]
    q_cmd: np.ndarray
    q_sim: np.ndarray
    length: np.ndarray
    dt: float
    speed: float
    settle_s: float
    wall_s: float

    def __len__(self) -> int:
        return len(self.length)


def check_paths(q: np.ndarray) -> np.ndarray:
    """``q`` as float64 (N, L+1, 7) with finite values, or a one-line error."""
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 3 or q.shape[-1] != DOF or q.shape[0] == 0 or q.shape[1] < 2:
        raise MotioncompError(f"trajectories must have shape (N >= 1, L+1 >= 2, {DOF}), got {q.shape}")
    if not np.isfinite(q).all():
        bad = int(np.flatnonzero(~np.isfinite(q).all(axis=(1, 2)))[0])
        raise MotioncompError(f"trajectory {bad} contains NaN or infinite joint values")
    return q


def _pad(streams: list[np.ndarray]) -> np.ndarray:
    length = max(len(s) for s in streams)
    return np.stack([np.concatenate([s, np.repeat(s[-1:], length - len(s), 0)]) for s in streams])


def execute_trajectories(q: np.ndarray, speed: float = 1.0, settle_s: float = SETTLE_S,
                         limits: JointLimits | None = None, limit_jerk: bool = True,
                         progress: bool = False) -> ExecutionResult:
    """Time-parameterise each path of ``q`` (N, L+1, 7) at ``speed`` × the limits and run it in physics.

    Each trajectory starts at its first state at rest, runs at 1 kHz under the impedance controller
    and holds its last state for ``settle_s``; ``check_rollout`` judges it against the unscaled limits.
    """
    q = check_paths(q)
    limits = limits or fr3_limits()
    limits.scaled(speed)  # one-line error for a non-positive speed before any work
    controller = ImpedanceController(physics_model(CONTROL_DT), limits)
    recs, cmd, sim, wall = [], [], [], 0.0
    for path in tqdm(q, desc="execute", unit="traj", disable=not progress):
        ref, raw_jerk = reference(path, limits, speed, CONTROL_DT, limit_jerk)
        rollout = simulate(ref, controller, settle_s)
        rec = check_rollout(rollout, limits, float(limits.margin(path).min()))
        rec["raw_peak_jerk"] = raw_jerk
        recs.append(rec)
        cmd.append(rollout.q_ref)
        sim.append(rollout.q)
        wall += rollout.wall_s
    records = {k: np.array([r[k] for r in recs]) for k in SCALARS + ("peak_torque",)}
    records["reasons"] = np.array(["; ".join(r["reasons"]) for r in recs], dtype=str)
    return ExecutionResult(records, _pad(cmd), _pad(sim), np.array([len(s) for s in sim]), CONTROL_DT,
                           float(speed), float(settle_s), wall)


def summarize(result: ExecutionResult) -> dict:
    """Fractions (executable, collisions, saturated), medians and worst cases, and the reasons' counts."""
    r = result.records
    reasons: dict[str, int] = {}
    for line in r["reasons"]:
        for reason in filter(None, str(line).split("; ")):
            key = reason.split(":")[0]
            reasons[key] = reasons.get(key, 0) + 1
    simulated = float(result.length.sum() * result.dt)
    return {
        "n": len(result), "speed": result.speed,
        "fraction_executable": float(r["executable"].mean()),
        "fraction_self_collision": float(r["self_collision"].mean()),
        "fraction_floor_collision": float(r["floor_collision"].mean()),
        "fraction_saturated": float((r["saturation"] > 0).mean()),
        "median_duration_s": float(np.median(r["duration"])),
        "median_track_max_m": float(np.median(r["track_max"])), "max_track_max_m": float(r["track_max"].max()),
        "median_track_mean_m": float(np.median(r["track_mean"])),
        "min_limit_margin_rad": float(r["limit_margin"].min()),
        "median_torque_ratio": float(np.median(r["torque_ratio"])), "max_torque_ratio": float(r["torque_ratio"].max()),
        "median_peak_jerk": float(np.median(r["peak_jerk"])), "max_peak_jerk": float(r["peak_jerk"].max()),
        "median_raw_peak_jerk": float(np.median(r["raw_peak_jerk"])),
        "reasons": reasons, "simulated_s": simulated, "physics_wall_s": result.wall_s,
        "realtime_factor": simulated / result.wall_s if result.wall_s > 0 else float("inf"),
    }
