"""Execute a set of joint trajectories in MuJoCo physics: timing, simulation, checks, records, summary."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tqdm.auto import tqdm

from motioncomp.execution.checks import check_rollout
from motioncomp.execution.controller import CONTROL_DT, ImpedanceController, physics_model
from motioncomp.execution.reference import reference
from motioncomp.execution.simulate import SETTLE_S, simulate
from motioncomp.robot.fr3 import DOF
from motioncomp.robot.limits import JointLimits, fr3_limits
from motioncomp.robot.timing import TimingTooLong
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.shapes import Scene

SCALARS = ("duration", "track_max", "track_mean", "self_collision", "floor_collision", "obstacle_collision",
           "limit_margin", "path_margin", "torque_ratio", "saturation", "peak_jerk", "raw_peak_jerk", "executable")
MAX_DURATION_S = 120.0  # default cap on a motion's timing: demonstrations last seconds; beyond it, not simulated
MAX_SETTLE_S = 60.0  # longest hold after a motion (the hold is simulated at 1 kHz too)
FAR_OUTSIDE_RAD = 2 * np.pi  # a joint over a full turn past its stop: not a configuration of the arm, not timed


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


def untimed_record(path_margin: float, why: str) -> dict:
    """The record of a path that could not be time-parameterised: NaN measures, not executable."""
    rec = {k: np.nan for k in SCALARS}
    rec.update(self_collision=False, floor_collision=False, obstacle_collision=False, path_margin=path_margin, executable=False,
               peak_torque=np.full(DOF, np.nan), reasons=[f"timing: {why}"])
    return rec


def _pad(streams: list[np.ndarray]) -> np.ndarray:
    length = max(len(s) for s in streams)
    return np.stack([np.concatenate([s, np.repeat(s[-1:], length - len(s), 0)]) for s in streams])


def _check_settle(settle_s: float) -> None:
    if not (np.isfinite(settle_s) and 0 <= settle_s <= MAX_SETTLE_S):
        raise MotioncompError(f"the settle time must be 0 to {MAX_SETTLE_S:g} seconds, got {settle_s}")


def _not_simulated(margin: float, reason: str, **fields) -> dict:
    return {**untimed_record(margin, ""), **fields, "reasons": [reason]}


def _execute_path(path: np.ndarray, controller: ImpedanceController, limits: JointLimits, speed: float,
                  settle_s: float, limit_jerk: bool, max_duration_s: float | None):
    """(record, commanded stream, simulated stream, physics wall time) of one path."""
    margin = float(limits.margin(path).min())
    if margin < -FAR_OUTSIDE_RAD:
        return _not_simulated(margin, f"path_outside_limits: by {-margin:.3g} rad (not timed)"), path[:1], path[:1], 0.0
    try:
        ref, raw_jerk = reference(path, limits, speed, CONTROL_DT, limit_jerk, max_duration_s)
    except TimingTooLong as e:
        rec = _not_simulated(margin, f"too_slow: {e}", duration=e.duration if e.timed else np.nan)
        return rec, path[:1], path[:1], 0.0
    except MotioncompError as e:  # no timing exists: infeasible, not bad input
        return untimed_record(margin, str(e)), path[:1], path[:1], 0.0
    rollout = simulate(ref, controller, settle_s)
    rec = {**check_rollout(rollout, limits, margin), "raw_peak_jerk": raw_jerk}
    return rec, rollout.q_ref, rollout.q, rollout.wall_s


def execute_trajectories(q: np.ndarray, speed: float = 1.0, settle_s: float = SETTLE_S,
                         limits: JointLimits | None = None, limit_jerk: bool = True,
                         progress: bool = False, max_duration_s: float | None = MAX_DURATION_S,
                         scene: Scene | None = None) -> ExecutionResult:
    """Time-parameterise each path of ``q`` (N, L+1, 7) at ``speed`` × the limits and run it in physics.

    Each trajectory starts at its first state at rest, runs at 1 kHz under the impedance controller
    and holds its last state for ``settle_s``; ``check_rollout`` judges it against the unscaled limits.
    A path whose timing lasts longer than ``max_duration_s`` (None: no cap) is not simulated, nor
    one more than :data:`FAR_OUTSIDE_RAD` outside the joint limits: each is recorded as not
    executable, with the reason (and the duration when it was timed). With a ``scene`` its obstacles
    and table are in the physics, and a contact of the arm with one of them is an ``obstacle_collision``.
    """
    q = check_paths(q)
    limits = limits or fr3_limits()
    limits.scaled(speed)  # one-line errors for a bad speed or settle time before any work
    _check_settle(settle_s)
    controller = ImpedanceController(physics_model(CONTROL_DT, scene), limits)
    recs, cmd, sim, wall = [], [], [], 0.0
    for path in tqdm(q, desc="execute", unit="traj", disable=not progress):
        rec, q_cmd, q_sim, seconds = _execute_path(path, controller, limits, speed, settle_s, limit_jerk,
                                                   max_duration_s)
        recs.append(rec)
        cmd.append(q_cmd)
        sim.append(q_sim)
        wall += seconds
    records = {k: np.array([r[k] for r in recs]) for k in SCALARS + ("peak_torque",)}
    records["reasons"] = np.array(["; ".join(r["reasons"]) for r in recs], dtype=str)
    return ExecutionResult(records, _pad(cmd), _pad(sim), np.array([len(s) for s in sim]), CONTROL_DT,
                           float(speed), float(settle_s), wall)


def _finite(x: np.ndarray, reduce) -> float | None:
    """``reduce`` over the finite entries of ``x`` (NaN marks untimed paths); None when there are none."""
    x = x[np.isfinite(x)]
    return float(reduce(x)) if len(x) else None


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
        "fraction_obstacle_collision": float(r["obstacle_collision"].mean()),
        "fraction_saturated": float((r["saturation"] > 0).mean()),
        "median_duration_s": _finite(r["duration"], np.median),
        "median_track_max_m": _finite(r["track_max"], np.median), "max_track_max_m": _finite(r["track_max"], np.max),
        "median_track_mean_m": _finite(r["track_mean"], np.median),
        "min_limit_margin_rad": _finite(r["limit_margin"], np.min),
        "median_torque_ratio": _finite(r["torque_ratio"], np.median), "max_torque_ratio": _finite(r["torque_ratio"], np.max),
        "median_peak_jerk": _finite(r["peak_jerk"], np.median), "max_peak_jerk": _finite(r["peak_jerk"], np.max),
        "median_raw_peak_jerk": _finite(r["raw_peak_jerk"], np.median),
        "reasons": reasons, "simulated_s": simulated, "physics_wall_s": result.wall_s,
        "realtime_factor": simulated / result.wall_s if result.wall_s > 0 else None,
    }


def format_summary(summary: dict) -> str:
    """One line for the terminal: fraction executable, median tracking error and duration, physics speed."""
    def num(key: str, scale: float = 1.0, fmt: str = ".3f") -> str:
        return "n/a" if summary[key] is None else format(summary[key] * scale, fmt)

    return (f"{summary['fraction_executable']:.1%} of {summary['n']} executable at speed {summary['speed']:g}; "
            f"median max tracking error {num('median_track_max_m', 1e3)} mm, median duration "
            f"{num('median_duration_s')} s, physics {num('realtime_factor', fmt='.1f')}x real time")
