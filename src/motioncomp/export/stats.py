"""Per-feature statistics in LeRobot's ``stats.json`` layout: min, max, mean, std, count and quantiles.

LeRobot reduces over the frame axis, keeps a length-1 axis for scalar features, uses the
population standard deviation and reports ``count`` as a one-element list. Its quantiles come
from 5000-bin histograms; these are exact (``numpy.quantile``), so they agree to within a bin.
"""

from __future__ import annotations

import numpy as np

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)


def feature_stats(values: np.ndarray) -> dict[str, list]:
    """Statistics of one feature over its frames: ``values`` is (frames,) or (frames, dim).

    Every entry is a list of length ``dim`` (1 for a scalar feature), ``count`` is ``[frames]``.
    """
    x = np.asarray(values, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"feature values must be (frames,) or (frames, dim) with frames > 0, got {x.shape}")
    stats = {
        "min": x.min(axis=0),
        "max": x.max(axis=0),
        "mean": x.mean(axis=0),
        "std": x.std(axis=0),
        "count": np.array([x.shape[0]]),
    }
    for q in QUANTILES:
        stats[f"q{round(q * 100):02d}"] = np.quantile(x, q, axis=0)
    return {k: v.tolist() for k, v in stats.items()}


def columns_stats(columns: dict[str, np.ndarray]) -> dict[str, dict[str, list]]:
    """:func:`feature_stats` of every column, keyed by feature name (the ``stats.json`` object)."""
    return {name: feature_stats(values) for name, values in columns.items()}


def flat_episode_stats(columns: dict[str, np.ndarray], bounds: np.ndarray) -> dict[str, list]:
    """Per-episode statistics as episodes-table columns ``stats/<feature>/<stat>``, one row per episode.

    ``bounds`` (episodes + 1,) holds the first frame of each episode and the total frame count.
    """
    rows = [columns_stats({k: v[a:b] for k, v in columns.items()}) for a, b in zip(bounds[:-1], bounds[1:])]
    flat: dict[str, list] = {}
    for name, stats in rows[0].items():
        for stat in stats:
            flat[f"stats/{name}/{stat}"] = [row[name][stat] for row in rows]
    return flat
