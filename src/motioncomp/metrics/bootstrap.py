"""Bootstrap confidence intervals for the unbiased MMD^2, reusing one set of Gram matrices.

Each replicate resamples both sets with replacement. The unbiased estimator leaves out the
pairs of a trajectory with itself; in a resample the same trajectory can appear several times,
so a replicate leaves out every pair whose two draws are the SAME ORIGINAL trajectory (same
index into the set), not only the diagonal of the resampled matrix. Keeping those duplicate
pairs would add k(x, x) = 1 terms with weight ~1/m and push every replicate up by about
(1 - mean k_xx)/m + (1 - mean k_yy)/n, which is as large as the noise floor for m = 250.

With the draw counts ``w`` (how often each trajectory was drawn) a replicate is::

    w_x' K0_xx w_x / (m^2 - |w_x|^2) + w_y' K0_yy w_y / (n^2 - |w_y|^2) - 2 w_x' K_xy w_y / (m n)

(``K0`` = Gram matrix with a zeroed diagonal), so all replicates are a few matrix products.
Its mean over replicates is close to the full-sample value, and the interval is the percentile
interval of the replicates. The two sets are resampled independently, also for paired sets.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from motioncomp.metrics.mmd import (DEFAULT_GAMMA, check_joint_pair, check_trajectory_pair, fk_points, grams,
                                    mmd_from_grams, points_to_features)
from motioncomp.runtime.errors import MotioncompError


def _counts(rng: np.random.Generator, n_boot: int, size: int) -> np.ndarray:
    """Draw counts (n_boot, size): how often each item was drawn in each resample of ``size``."""
    idx = rng.integers(0, size, (n_boot, size))
    flat = idx + size * np.arange(n_boot)[:, None]
    return np.bincount(flat.ravel(), minlength=n_boot * size).reshape(n_boot, size).astype(np.float64)


def _within(K: np.ndarray, W: np.ndarray) -> np.ndarray:
    K0 = K - np.diag(np.diag(K))
    pairs = W.shape[1] ** 2 - (W**2).sum(1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return ((W @ K0) * W).sum(1) / pairs  # NaN when a resample drew one trajectory only


def bootstrap_from_grams(
    Kxx: np.ndarray, Kyy: np.ndarray, Kxy: np.ndarray, n_boot: int = 200, seed: int = 0, level: float = 0.95
) -> dict:
    """Value and percentile interval of the unbiased MMD^2 from precomputed Gram matrices.

    Returns ``dict(value, low, high, n_boot, level, replicates)``; ``n_boot`` counts the replicates
    used (a replicate whose resample holds one distinct trajectory has no within-set pairs and is
    dropped, which only happens for tiny sets).
    """
    if n_boot < 1:
        raise MotioncompError(f"n_boot must be at least 1, got {n_boot}")
    if not 0.0 < level < 1.0:
        raise MotioncompError(f"level must lie in (0, 1), got {level}")
    m, n = Kxx.shape[0], Kyy.shape[0]
    rng = np.random.default_rng(seed)
    Wx, Wy = _counts(rng, n_boot, m), _counts(rng, n_boot, n)
    cross = ((Wx @ Kxy) * Wy).sum(1) / (m * n)
    reps = _within(Kxx, Wx) + _within(Kyy, Wy) - 2.0 * cross
    reps = reps[np.isfinite(reps)]
    if reps.size == 0:
        raise MotioncompError("every bootstrap replicate was degenerate; the sets are too small")
    alpha = (1.0 - level) / 2.0
    low, high = np.quantile(reps, [alpha, 1.0 - alpha])
    return dict(
        value=mmd_from_grams(Kxx, Kyy, Kxy), low=float(low), high=float(high),
        n_boot=int(reps.size), level=float(level), replicates=reps,
    )


def mmd_bootstrap(
    X,
    Y,
    n_boot: int = 200,
    seed: int = 0,
    level: float = 0.95,
    gamma: float = DEFAULT_GAMMA,
    space: str = "fk",
    control_points: Sequence[str] | None = None,
    fk=None,
) -> dict:
    """Bootstrap CI of an MMD between joint trajectories X (m, L+1, 7) and Y (n, L+1, 7).

    ``space`` is ``"fk"`` (MMD-FK, optionally on ``control_points``), ``"ee"`` or ``"config"``.
    Returns ``dict(value, low, high, n_boot, level, replicates)``; deterministic for a given seed.
    """
    if space == "config":
        X, Y = check_trajectory_pair(X, Y)
        FX, FY = X.reshape(len(X), 1, -1), Y.reshape(len(Y), 1, -1)
    elif space in ("fk", "ee"):
        X, Y = check_joint_pair(X, Y, fk)
        if space == "ee":
            from motioncomp.robot.fr3 import EE_SITE

            control_points = [EE_SITE if fk is None else fk.ee_site]
        FX = points_to_features(fk_points(X, control_points, fk))
        FY = points_to_features(fk_points(Y, control_points, fk))
    else:
        raise MotioncompError(f"unknown space '{space}'; valid: fk, ee, config")
    return bootstrap_from_grams(*grams(FX, FY, gamma), n_boot=n_boot, seed=seed, level=level)
