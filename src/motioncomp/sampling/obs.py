"""Initial states q0 to sample from: ``home``, ``data:DIR`` (held-out demonstrations) or ``FILE.npy``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motioncomp.data.split import DEFAULT_SPLIT_SEED, DEFAULT_VAL_FRACTION, split_indices
from motioncomp.robot.fr3 import DOF, home_qpos, joint_limits
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet, load_q0_array, load_trajectories

OBS_FORMS = "'home', 'data:DIR' (held-out demonstrations of a dataset) or 'FILE.npy' (q0 of shape (m, 7) or (7,))"


def held_out(path: Path, val_fraction: float = DEFAULT_VAL_FRACTION, seed: int = DEFAULT_SPLIT_SEED) -> TrajectorySet:
    """The held-out (validation) demonstrations of a dataset: the split that training leaves out."""
    ts = load_trajectories(path)
    _, val_idx = split_indices(len(ts), val_fraction, seed)
    if len(val_idx) == 0:
        raise MotioncompError(f"{path} has no held-out demonstrations ({len(ts)} in all)")
    return ts.subset(val_idx)


def _take(q0: np.ndarray, n: int, seed: int) -> np.ndarray:
    """n states from m: all of them repeated in order when n >= m, else a seeded subset (kept in order)."""
    m = q0.shape[0]
    if n >= m:
        return q0[np.arange(n) % m]
    pick = np.sort(np.random.default_rng(seed).choice(m, size=n, replace=False))
    return q0[pick]


def resolve_obs(spec: str, n: int, seed: int = 0, dof: int = DOF) -> np.ndarray:
    """q0 (n, dof) in radians for an ``--obs`` spec (``dof``: the policy's joints, the FR3's 7).

    ``data:DIR`` gives the initial states of DIR's held-out demonstrations (the same split that
    ``train`` holds out), in order, repeated cyclically when ``n`` exceeds their number; when ``n``
    is smaller, a subset drawn with ``seed``. ``FILE.npy`` is treated the same way.
    """
    if n <= 0:
        raise MotioncompError(f"--n must be > 0, got {n}")
    if spec == "home":
        q0 = home_qpos()[None]
    elif spec.startswith("data:"):
        q0 = held_out(Path(spec[len("data:"):])).q0
    elif spec.endswith(".npy"):
        q0 = load_q0_array(Path(spec), "obs file", dof)
    else:
        raise MotioncompError(f"unknown --obs '{spec}': use {OBS_FORMS}")
    q0 = np.asarray(q0, dtype=np.float64)
    if q0.shape[-1] != dof:
        raise MotioncompError(f"obs '{spec}' has initial states of {q0.shape[-1]} joints, the policy takes {dof}")
    if not np.isfinite(q0).all():
        raise MotioncompError(f"obs '{spec}' contains NaN or inf")
    lo, hi = joint_limits()
    if (q0 < lo - 1e-6).any() or (q0 > hi + 1e-6).any():
        raise MotioncompError(f"obs '{spec}' has initial states outside the FR3 joint limits")
    return _take(q0, n, seed)
