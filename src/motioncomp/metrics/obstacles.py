"""Per-scene measures of a method in an obstacle study and their bootstrap intervals over scenes.

Every interval is a 95% percentile bootstrap over scenes (resampling scenes with replacement, seeded), as
``{"value", "low", "high", "n"}``; ratios are of means (the method's mean over the scenes / the raw skill's
at the same scenes), resampled jointly so the pairing by scene is kept.
"""

from __future__ import annotations

import numpy as np

from motioncomp.robot.kinematics import default_fk


def _draws(n: int, n_boot: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, n, size=(n_boot, n))


def _interval(values, stat, n_boot: int, seed: int) -> dict:
    """``stat`` (a numpy reduction taking ``axis``) of ``values`` (NaN ignored) with its bootstrap interval."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return {"value": None, "low": None, "high": None, "n": 0}
    lo, hi = np.percentile(stat(v[_draws(len(v), n_boot, seed)], axis=1), [2.5, 97.5])
    return {"value": float(stat(v)), "low": float(lo), "high": float(hi), "n": int(len(v))}


def mean_interval(values, n_boot: int = 1000, seed: int = 0) -> dict:
    """The mean of ``values`` (NaN ignored) with its bootstrap interval over the entries."""
    return _interval(values, np.mean, n_boot, seed)


def ratio_interval(num, den, n_boot: int = 1000, seed: int = 0) -> dict:
    """mean(num) / mean(den) over the scenes where both are finite, with a paired bootstrap interval."""
    a, b = np.asarray(num, dtype=np.float64), np.asarray(den, dtype=np.float64)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    if len(a) == 0 or b.mean() <= 0:
        return {"value": None, "low": None, "high": None, "n": int(len(a))}
    idx = _draws(len(a), n_boot, seed)
    reps = a[idx].mean(1) / np.maximum(b[idx].mean(1), 1e-300)
    lo, hi = np.percentile(reps, [2.5, 97.5])
    return {"value": float(a.mean() / b.mean()), "low": float(lo), "high": float(hi), "n": int(len(a))}


def end_points(q: np.ndarray) -> np.ndarray:
    """End-effector positions (N, 3) at the last state of each trajectory of q (N, T, 7)."""
    return default_fk().ee(np.asarray(q, dtype=np.float64)[:, -1])


def task_targets(draws: np.ndarray) -> np.ndarray:
    """Per scene, the raw skill's median end point (N, 3) over its draws (N, D, T, 7) from that start."""
    n, d = draws.shape[:2]
    return np.median(end_points(draws.reshape(n * d, *draws.shape[2:])).reshape(n, d, 3), axis=1)


def task_success(q: np.ndarray, targets: np.ndarray, tolerance: float) -> np.ndarray:
    """Whether each trajectory of q (N, T, 7) ends within ``tolerance`` (m) of its scene's target (N, 3)."""
    return np.linalg.norm(end_points(q) - targets, axis=1) <= tolerance


def median_interval(values, n_boot: int = 1000, seed: int = 0) -> dict:
    """The median of ``values`` (NaN ignored) with its bootstrap interval over the entries."""
    return _interval(values, np.median, n_boot, seed)


def median_ratio_interval(num, den, n_boot: int = 1000, seed: int = 0) -> dict:
    """The median over scenes of num_i / den_i (where both are finite and den_i > 0) with its bootstrap interval: one
    scene with a long detour does not dominate it, as it does a ratio of means."""
    a, b = np.asarray(num, dtype=np.float64), np.asarray(den, dtype=np.float64)
    ok = np.isfinite(a) & np.isfinite(b) & (b > 0)
    return median_interval(a[ok] / b[ok], n_boot, seed)
