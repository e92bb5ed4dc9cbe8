"""Which mode should a blend keep? Distances between each mode's and the circle's motions from the same q0.

A blend samples p_multi^w1 · p_circle^w2. Where the multi-modal policy's modes do not overlap,
p_multi^w1 near mode k is (π_k p_k)^w1, so the blend's mass near mode k is about
π_k^w1 ∫ p_k^w1 p_circle^w2: the mode that *overlaps the circle most in the space where the scores
are added* (joint space, given q0) wins, exponentially in their distance for narrow, near-
deterministic demonstrations. This module measures that distance, paired per initial state:

- ``joint``: mean over states and joints of (Δq_mode - Δq_circle)^2, Δq = q_t - q0 (rad^2);
- ``task``: mean over states of |Δee_mode - Δee_circle|^2, start-relative end-effector paths (m^2).

``nearest`` is the mode with the smaller mean gap; ``agreement`` compares, sample by sample,
the mode a composed sample was assigned to with the mode nearest the circle at its q0.
"""

from __future__ import annotations

import numpy as np

from motioncomp.errors import MotioncompError
from motioncomp.experiments.measures import relative_paths
from motioncomp.io import TrajectorySet


def _check_paired(a: TrajectorySet, b: TrajectorySet) -> None:
    if a.q.shape != b.q.shape or not np.allclose(a.q[:, 0], b.q[:, 0], atol=1e-9):
        raise MotioncompError("overlap needs two sets drawn row by row from the same initial states")


def gaps(mode: TrajectorySet, circle: TrajectorySet) -> dict[str, np.ndarray]:
    """Per-initial-state joint (rad^2) and task (m^2) squared gaps between two paired sets, each (n,)."""
    _check_paired(mode, circle)
    dq = (mode.q - mode.q[:, :1]) - (circle.q - circle.q[:, :1])
    de = relative_paths(mode) - relative_paths(circle)  # (n, (L+1)*3)
    return {"joint": (dq**2).mean(axis=(1, 2)), "task": (de**2).sum(1) / mode.q.shape[1]}


def mode_overlap(modes: dict[str, TrajectorySet], circle: TrajectorySet) -> dict:
    """Mean gaps of each mode to the circle, the nearest mode in joint and task space, and per-state picks."""
    per = {m: gaps(ts, circle) for m, ts in modes.items()}
    names = list(modes)
    out: dict = {"mean_gap": {space: {m: float(per[m][space].mean()) for m in names} for space in ("joint", "task")}}
    for space in ("joint", "task"):
        stacked = np.stack([per[m][space] for m in names], 1)
        out[f"nearest_{space}"] = min(names, key=lambda m: out["mean_gap"][space][m])
        out[f"picks_{space}"] = [names[i] for i in stacked.argmin(1)]
    return out


def agreement(assigned: list[str], picks: list[str]) -> float:
    """Fraction of samples whose assigned mode is the one nearest the circle at the sample's own q0."""
    if len(assigned) != len(picks):
        raise MotioncompError(f"{len(assigned)} samples but {len(picks)} initial states")
    return float(np.mean([a == p for a, p in zip(assigned, picks)]))
