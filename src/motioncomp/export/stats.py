"""Per-feature statistics in LeRobot's ``stats.json`` layout: min, max, mean, std, count and quantiles.

LeRobot reduces over the frame axis, keeps a length-1 axis for scalar features, uses the
population standard deviation and reports ``count`` as a one-element list. Its quantiles come
from 5000-bin histograms; these are exact (``numpy.quantile``), so they agree to within a bin.
"""

from __future__ import annotations

import numpy as np

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)


def _reduce(x: np.ndarray, axis: int) -> dict[str, np.ndarray]:
    stats = {"min": x.min(axis=axis), "max": x.max(axis=axis), "mean": x.mean(axis=axis), "std": x.std(axis=axis)}
    for q, value in zip(QUANTILES, np.quantile(x, QUANTILES, axis=axis)):
        stats[f"q{round(q * 100):02d}"] = value
    return stats


def _as_2d(values: np.ndarray) -> np.ndarray:
    x = np.asarray(values, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"feature values must be (frames,) or (frames, dim) with frames > 0, got {x.shape}")
    return x


def feature_stats(values: np.ndarray) -> dict[str, list]:
    """Statistics of one feature over its frames: ``values`` is (frames,) or (frames, dim).

    Every entry is a list of length ``dim`` (1 for a scalar feature), ``count`` is ``[frames]``.
    """
    x = _as_2d(values)
    stats = {k: v.tolist() for k, v in _reduce(x, 0).items()}
    return {**stats, "count": [x.shape[0]]}


def columns_stats(columns: dict[str, np.ndarray]) -> dict[str, dict[str, list]]:
    """:func:`feature_stats` of every column, keyed by feature name (the ``stats.json`` object)."""
    return {name: feature_stats(values) for name, values in columns.items()}


def flat_episode_stats(columns: dict[str, np.ndarray], episodes: int) -> dict[str, list]:
    """Per-episode statistics as episodes-table columns ``stats/<feature>/<stat>``, one row per episode.

    The columns hold ``episodes`` episodes of one length, one after the other.
    """
    flat: dict[str, list] = {}
    for name, values in columns.items():
        x = _as_2d(values)
        x = x.reshape(episodes, x.shape[0] // episodes, x.shape[1])
        stats = {k: v.tolist() for k, v in _reduce(x, 1).items()}
        stats["count"] = [[x.shape[1]]] * episodes
        for stat in ("min", "max", "mean", "std", "count", *(k for k in stats if k.startswith("q"))):
            flat[f"stats/{name}/{stat}"] = stats[stat]
    return flat
