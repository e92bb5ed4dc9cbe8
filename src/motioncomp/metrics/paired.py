"""A paired bootstrap of MMD-FK for several methods judged on one ground truth at the same initial states.

When every set holds one trajectory per initial state, row i of each drawn at state i, a replicate
resamples the *states*: the same draw counts ``w`` (how often each state was drawn) weight every
set, so the replicates of two methods, and of their ratio, share the luck of which states were
drawn. A replicate of the unbiased MMD^2 of set X to the truth Y is::

    w' K0_xx w / (n^2 - |w|^2) + w' K0_yy w / (n^2 - |w|^2) - 2 (w' K0_xy w + w' diag K_xy) / (n^2 - |w|^2 + n)

(``K0`` = Gram matrix with a zeroed diagonal, as in :mod:`motioncomp.metrics.bootstrap`). In the
cross term a state drawn w times pairs its method sample with its own ground truth w times (its
row pair), not w^2 times: the w^2 - w duplicate pairs would repeat the row pair, which is closer
than any pair of different states, and pull every replicate below the full-sample value. The
interval of a method and of a reduction are percentile intervals of these replicates.
"""

from __future__ import annotations

import numpy as np

from motioncomp.metrics.bootstrap import _counts, _within
from motioncomp.metrics.mmd import DEFAULT_GAMMA, kernel_gram, mmd_from_grams
from motioncomp.runtime.errors import MotioncompError


def paired_replicates(features: dict[str, np.ndarray], truth: str, gamma: float = DEFAULT_GAMMA,
                      n_boot: int = 200, seed: int = 0) -> dict[str, dict]:
    """MMD^2 of every set in ``features`` (each (n, M, D), rows paired by state) to the set ``truth``.

    Returns per name (``truth`` left out) ``{"value", "replicates"}``: the full-sample value and
    ``n_boot`` replicates drawn with state counts shared by every name.
    """
    n = features[truth].shape[0]
    if any(f.shape[0] != n for f in features.values()):
        raise MotioncompError("a paired bootstrap needs one trajectory per initial state in every set")
    if n < 3 or n_boot < 1:
        raise MotioncompError(f"a paired bootstrap needs n >= 3 states and n_boot >= 1, got {n}, {n_boot}")
    W = _counts(np.random.default_rng(seed), n_boot, n)
    Ky = kernel_gram(features[truth], features[truth], gamma)
    within_y = _within(Ky, W)
    out = {}
    for name, F in features.items():
        if name == truth:
            continue
        Kx, Kxy = kernel_gram(F, F, gamma), kernel_gram(F, features[truth], gamma)
        diag = np.diag(Kxy)
        cross = (((W @ (Kxy - np.diag(diag))) * W).sum(1) + W @ diag) / (n**2 - (W**2).sum(1) + n)
        reps = _within(Kx, W) + within_y - 2.0 * cross
        out[name] = {"value": mmd_from_grams(Kx, Ky, Kxy), "replicates": reps}
    return out


def interval(value: float, replicates: np.ndarray, level: float = 0.95) -> dict:
    """``{"value", "low", "high", "n_boot"}``: ``value`` with the percentile interval of its finite replicates."""
    reps = np.asarray(replicates, np.float64)
    reps = reps[np.isfinite(reps)]
    if reps.size == 0:
        raise MotioncompError("every bootstrap replicate was degenerate; the sets are too small")
    a = (1.0 - level) / 2.0
    low, high = np.quantile(reps, [a, 1.0 - a])
    return {"value": float(value), "low": float(low), "high": float(high), "n_boot": int(reps.size)}


def reduction(method: dict, baseline: dict, level: float = 0.95) -> dict:
    """The relative reduction ``1 - method / baseline`` of two :func:`paired_replicates` entries, with its interval."""
    with np.errstate(divide="ignore", invalid="ignore"):
        reps = 1.0 - method["replicates"] / baseline["replicates"]
        value = 1.0 - method["value"] / baseline["value"] if baseline["value"] != 0 else float("nan")
    return interval(value, reps, level)


def paired_endpoint_error(ee: np.ndarray, ee_truth: np.ndarray) -> float:
    """Mean distance [m] between the final end-effector displacements of two paired sets of paths (N, L+1, 3).

    Row i of both starts at the same initial state, so this is how far, on average, a method's
    motion ends from where the ground truth's motion at that state ends.
    """
    from motioncomp.metrics.endpoint import final_displacement

    if ee.shape != ee_truth.shape:
        raise MotioncompError(f"paired end points need sets of equal shape, got {ee.shape} and {ee_truth.shape}")
    return float(np.linalg.norm(final_displacement(ee) - final_displacement(ee_truth), axis=1).mean())
