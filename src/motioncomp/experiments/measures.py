"""The numbers the experiments report: MMD-FK with bootstrap CIs and protocol, directions, lengths, modes.

Every MMD-FK figure is a dict ``{"value", "low", "high", "protocol", "m", "n", "n_boot", "seed"}``
(``report.format_cell`` prints it as ``v [lo, hi]``). ``protocol`` is ``"paired"`` when both
sets start from the same initial states (biased low, can be negative), ``"partly paired"`` when
some are shared and ``"independent"`` otherwise; a noise floor is always computed with the same protocol as the numbers beside it.
"""

from __future__ import annotations

import zlib

import numpy as np

from motioncomp.io import TrajectorySet
from motioncomp.metrics import DEFAULT_GAMMA, bootstrap_from_grams, comparison_protocol, fk_points
from motioncomp.metrics.mmd import grams, points_to_features
from motioncomp.viz.paths import ee_paths

AXES = ("+x", "-x", "+y", "-y", "+z", "-z")


class MMDTable:
    """MMD-FK between named trajectory sets, with FK run once per set and a bootstrap CI per pair."""

    def __init__(self, sets: dict[str, TrajectorySet], gamma: float = DEFAULT_GAMMA, n_boot: int = 200,
                 seed: int = 0, level: float = 0.95):
        self.sets, self.gamma, self.n_boot, self.seed, self.level = dict(sets), gamma, n_boot, seed, level
        self._features: dict[str, np.ndarray] = {}

    def features(self, name: str) -> np.ndarray:
        if name not in self._features:
            self._features[name] = points_to_features(fk_points(self.sets[name].q))
        return self._features[name]

    def __call__(self, a: str, b: str) -> dict:
        """MMD-FK(a, b) with its percentile bootstrap interval, protocol and the bootstrap seed."""
        seed = (self.seed + zlib.crc32(f"{a}|{b}".encode())) % 2**31
        boot = bootstrap_from_grams(*grams(self.features(a), self.features(b), self.gamma),
                                    n_boot=self.n_boot, seed=seed, level=self.level)
        qa, qb = self.sets[a].q, self.sets[b].q
        return {"value": boot["value"], "low": boot["low"], "high": boot["high"],
                "protocol": comparison_protocol(qa, qb),
                "m": len(qa), "n": len(qb), "n_boot": boot["n_boot"], "seed": seed}


def final_displacement(ts: TrajectorySet) -> np.ndarray:
    """End-effector displacement from the first to the last state, (N, 3) metres."""
    ee = ee_paths(ts)
    return ee[:, -1] - ee[:, 0]


def directions(ts: TrajectorySet) -> np.ndarray:
    """Each trajectory's dominant direction of final displacement: one of ``AXES`` per row."""
    d = final_displacement(ts)
    axis = np.abs(d).argmax(1)
    sign = np.take_along_axis(d, axis[:, None], 1)[:, 0] < 0
    return np.array([AXES[2 * a + int(s)] for a, s in zip(axis, sign)])


def direction_summary(ts: TrajectorySet, along: str = "+x") -> dict:
    """Fraction moving ``along`` (by final displacement), the fraction per direction, and lengths (m)."""
    dirs = directions(ts)
    length = np.linalg.norm(final_displacement(ts), axis=1)
    on = dirs == along
    return {"fraction": float(on.mean()), "per_direction": {a: float((dirs == a).mean()) for a in AXES},
            "mean_length_m": float(length.mean()),
            "mean_length_along_m": float(length[on].mean()) if on.any() else float("nan")}


def relative_paths(ts: TrajectorySet) -> np.ndarray:
    """End-effector paths relative to their start, (N, (L+1)*3)."""
    ee = ee_paths(ts)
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
    states = ee_paths(samples).shape[1]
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
