"""End-effector recordings as FR3 joint demonstrations, through the same DLS IK that ``generate`` uses (mink).

Each episode's positions (and orientations, if recorded) are interpolated onto an even grid at the
recording's median frame spacing; the start state is the static IK solution at the first pose from
a given initial state (``q0``, one per episode or one for all) or, without one, from the home pose
and then seeded random draws around it; the path is then tracked step by step with
:meth:`motioncomp.robot.ik.DiffIK.track` at that control period (its joint-velocity bound applies).
Without recorded orientations the target orientation is the start state's. An episode whose start
cannot be reached, or whose tracking error exceeds ``tolerance`` anywhere, is rejected and counted;
every episode's largest error is reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motioncomp.runtime.errors import MotioncompError

ATTEMPTS = 8  # start states tried per episode without a given q0


@dataclass(frozen=True)
class EEOptions:
    """How task-space recordings become joint demonstrations: the tolerance [m], initial states, seed."""

    columns: str | None = None
    tolerance: float = 0.01
    q0: Path | None = None
    seed: int = 0


def _check(i: int, t: np.ndarray, p: np.ndarray, w: np.ndarray | None) -> None:
    if len(t) < 2:
        raise MotioncompError(f"end-effector episode {i}: needs at least 2 frames, got {len(t)}")
    if not (np.isfinite(t).all() and np.all(np.diff(t) > 0)):
        raise MotioncompError(f"end-effector episode {i}: times must be finite and strictly increasing")
    if not np.isfinite(p).all() or (w is not None and not np.isfinite(w).all()):
        raise MotioncompError(f"end-effector episode {i}: positions or orientations hold NaN or inf")
    if w is not None and np.any(np.abs(np.linalg.norm(w, axis=1) - 1) > 1e-3):
        raise MotioncompError(f"end-effector episode {i}: the orientations are not unit quaternions (w, x, y, z)")


def _grid(t: np.ndarray, p: np.ndarray, w: np.ndarray | None):
    """Times, positions and rotation matrices (or None) on an even grid at the median spacing."""
    import mink

    dt = float(np.median(np.diff(t)))
    steps = max(1, int(round((t[-1] - t[0]) / dt)))
    grid = np.linspace(t[0], t[-1], steps + 1)
    pos = np.stack([np.interp(grid, t, p[:, k]) for k in range(3)], axis=1)
    if w is None:
        return grid, pos, None
    w = _aligned(w)
    quat = np.stack([np.interp(grid, t, w[:, k]) for k in range(4)], axis=1)
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return grid, pos, np.stack([mink.SO3(wxyz=q).as_matrix() for q in quat])


def _aligned(w: np.ndarray) -> np.ndarray:
    """Quaternions with signs flipped so that consecutive ones lie in the same hemisphere (for interpolation)."""
    out = w.copy()
    for k in range(1, len(out)):
        if np.dot(out[k], out[k - 1]) < 0:
            out[k] = -out[k]
    return out


def _starts(opts: EEOptions, i: int, rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, given) -> list:
    from motioncomp.robot.fr3 import home_qpos

    if given is not None:
        return [given[i % len(given)]]
    home = home_qpos()
    return [home] + [np.clip(home + rng.uniform(-0.4, 0.4, home.shape), lo, hi) for _ in range(ATTEMPTS - 1)]


def track_episode(i: int, episode, opts: EEOptions, rng: np.random.Generator, given) -> tuple:
    """(t, q) of episode ``i`` tracked by the IK and a note, or (None, the reason it was rejected)."""
    from motioncomp.robot.ik import DiffIK, IKConfig

    t, p, w = episode
    _check(i, t, p, w)
    grid, pos, rot = _grid(t, p, w)
    ik = DiffIK(IKConfig(dt=float(grid[1] - grid[0])))
    best = (np.inf, None)
    for q_init in _starts(opts, i, rng, ik.lower, ik.upper, given):
        target = rot[0] if rot is not None else ik.pose(q_init)[1]
        q0, err = ik.solve(pos[0], target, q_init=q_init, posture=q_init)
        if err < best[0] and ik.within_limits(q0):
            best = (err, q0)
        if best[0] <= opts.tolerance / 10:
            break
    if best[1] is None or best[0] > opts.tolerance:
        return None, f"the first pose is out of reach (IK error {best[0] * 1e3:.1f} mm > {opts.tolerance * 1e3:g} mm)"
    res = ik.track(best[1], pos[1:], None if rot is None else rot[1:])
    k = int(np.argmax(res.position_error))
    err = float(res.position_error[k])
    if err > opts.tolerance or not res.within_limits:
        why = "leaves the joint limits" if not res.within_limits else "cannot be tracked"
        return None, (f"{why}: tracking error {err * 1e3:.1f} mm at t = {grid[k]:.2f} s "
                      f"(--ee-tolerance {opts.tolerance * 1e3:g} mm)")
    note = f"tracked: largest error {err * 1e3:.2f} mm, mean {res.position_error.mean() * 1e3:.2f} mm"
    if rot is not None:
        note += f", orientation up to {np.degrees(res.orientation_error.max()):.2f} deg"
    return (grid, res.q), note


def track_episodes(episodes: list, opts: EEOptions) -> tuple[list, list[str], dict]:
    """Joint episodes from end-effector ``episodes``, the notes (one per episode) and the counts."""
    from motioncomp.data.generate import load_initial_states

    if not (np.isfinite(opts.tolerance) and opts.tolerance > 0):
        raise MotioncompError(f"--ee-tolerance must be a positive number of metres, got {opts.tolerance}")
    given = None if opts.q0 is None else load_initial_states(opts.q0)
    rng = np.random.default_rng(opts.seed)
    kept, notes, errors = [], [], []
    for i, episode in enumerate(episodes):
        joints, note = track_episode(i, episode, opts, rng, given)
        notes.append(f"end-effector episode {i}: {note}" if joints else f"rejected end-effector episode {i}: {note}")
        if joints:
            kept.append(joints)
    if not kept:
        raise MotioncompError(f"no end-effector episode could be tracked ({len(episodes)} tried; episode 0 "
                              f"{notes[0].split(': ', 1)[1]}); nothing written")
    return kept, notes, {"ee_episodes": len(episodes), "rejected_ik": len(episodes) - len(kept)}
