"""Study-level measures of trajectory sets: directions, lengths, nearest modes and mode overlap.

Every measure reads the sets' stored end-effector paths (``TrajectorySet.ee``, (N, L+1, 3)).

Overlap: which mode should a blend keep? A blend samples p_multi^w1 · p_circle^w2. Where the
multi-modal policy's modes do not overlap, p_multi^w1 near mode k is (π_k p_k)^w1, so the blend's
mass near mode k is about π_k^w1 ∫ p_k^w1 p_circle^w2: the mode that *overlaps the circle most in
the space where the scores are added* (joint space, given q0) wins, exponentially in their
distance for narrow, near-deterministic demonstrations. :func:`gaps` measures that distance,
paired per initial state:

- ``joint``: mean over states and joints of (Δq_mode - Δq_circle)^2, Δq = q_t - q0 (rad^2);
- ``task``: mean over states of |Δee_mode - Δee_circle|^2, start-relative end-effector paths (m^2).

In :func:`mode_overlap` ``nearest`` is the mode with the smaller mean gap; :func:`agreement`
compares, sample by sample, the mode a composed sample was assigned to with the mode nearest the
circle at its q0.
"""

from __future__ import annotations

import re

import numpy as np

from motioncomp.metrics.endpoint import final_displacement
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet

AXES = ("+x", "-x", "+y", "-y", "+z", "-z")
_UNIT = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}


def direction(name: str) -> np.ndarray:
    """Unit vector of a reach (``reach+y``) or of a circle's centre direction (``circle-yz@-y``, default +first axis)."""
    m = re.search(r"@([+-])([xyz])$", name) or re.match(r"reach([+-])([xyz])$", name)
    if m is None:
        plane = re.match(r"circle-([xyz])[xyz]$", name)
        if plane is None:
            raise MotioncompError(f"no direction in '{name}'")
        return _UNIT[plane.group(1)]
    return (1.0 if m.group(1) == "+" else -1.0) * _UNIT[m.group(2)]


def predicted_mode(modes: list[str], circle: str) -> str:
    """The mode the directional-similarity hypothesis predicts: the largest cosine to the centre direction."""
    c = direction(circle)
    return max(modes, key=lambda m: float(direction(m) @ c))


def directions(ts: TrajectorySet) -> np.ndarray:
    """Each trajectory's dominant direction of final displacement: one of ``AXES`` per row."""
    d = final_displacement(ts.ee_paths())
    axis = np.abs(d).argmax(1)
    sign = np.take_along_axis(d, axis[:, None], 1)[:, 0] < 0
    return np.array([AXES[2 * a + int(s)] for a, s in zip(axis, sign)])


def direction_summary(ts: TrajectorySet, along: str = "+x") -> dict:
    """Fraction moving ``along`` (by final displacement), the fraction per direction, and lengths (m)."""
    dirs = directions(ts)
    length = np.linalg.norm(final_displacement(ts.ee_paths()), axis=1)
    on = dirs == along
    return {"fraction": float(on.mean()), "n": int(len(dirs)),
            "per_direction": {a: float((dirs == a).mean()) for a in AXES}, "mean_length_m": float(length.mean()),
            "mean_length_along_m": float(length[on].mean()) if on.any() else float("nan")}


def relative_paths(ts: TrajectorySet) -> np.ndarray:
    """End-effector paths relative to their start, (N, (L+1)*3)."""
    ee = ts.ee_paths()
    return (ee - ee[:, :1]).reshape(len(ee), -1)


def nearest_reference(samples: TrajectorySet, references: dict[str, list[TrajectorySet]]) -> dict:
    """Which reference set each sample is nearest to, by mean squared end-effector path distance.

    Paths are taken relative to their start point, so the comparison is about the motion and not
    the initial state. For each sample, the distance to a reference set is the smallest mean
    (over the L+1 states) squared distance to any of its trajectories (1-nearest neighbour); the
    sample is assigned to the nearest set. Returns the fraction assigned to each set, the mean
    nearest distance (m^2) to each, and each sample's assignment (``assigned``, in sample order).
    """
    S = relative_paths(samples)
    names = list(references)
    states = samples.ee_paths().shape[1]
    dmin = []
    for name in names:
        R = np.concatenate([relative_paths(r) for r in references[name]])
        d2 = (S**2).sum(1)[:, None] + (R**2).sum(1)[None] - 2 * S @ R.T
        dmin.append(np.maximum(d2, 0).min(1) / states)
    dmin = np.stack(dmin, 1)
    pick = dmin.argmin(1)
    return {"fraction": {n: float((pick == i).mean()) for i, n in enumerate(names)},
            "mean_nearest_m2": {n: float(dmin[:, i].mean()) for i, n in enumerate(names)},
            "assigned": [names[i] for i in pick]}


def is_monotone(values, increasing: bool) -> bool:
    """Whether ``values`` strictly increase (or decrease) along their order."""
    d = np.diff(np.asarray(values, dtype=np.float64))
    return bool(np.all(d > 0) if increasing else np.all(d < 0))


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
