"""MMD-FK between named trajectory sets, each with a percentile bootstrap interval and its protocol.

Every entry is a dict ``{"value", "low", "high", "protocol", "m", "n", "n_boot", "seed"}``.
``protocol`` is ``"paired"`` when both sets start from the same initial states (biased low, can
be negative), ``"partly paired"`` when some are shared and ``"independent"`` otherwise, so a
noise floor computed by the same table carries the same protocol as the numbers beside it.
"""

from __future__ import annotations

import zlib

import numpy as np

from motioncomp.metrics.bootstrap import bootstrap_from_grams
from motioncomp.metrics.mmd import DEFAULT_GAMMA, comparison_protocol, fk_points, grams, points_to_features
from motioncomp.trajectories import TrajectorySet


class MMDTable:
    """MMD-FK between named trajectory sets, with FK run once per set and a bootstrap CI per pair.

    Each pair's bootstrap seed is ``seed + crc32("a|b")``, so an entry does not depend on which
    other pairs were asked for, or in what order.
    """

    def __init__(self, sets: dict[str, TrajectorySet], gamma: float = DEFAULT_GAMMA, n_boot: int = 200,
                 seed: int = 0, level: float = 0.95):
        self.sets, self.gamma, self.n_boot, self.seed, self.level = dict(sets), gamma, n_boot, seed, level
        self._features: dict[str, np.ndarray] = {}

    def features(self, name: str) -> np.ndarray:
        """The kernel features of set ``name`` (its FK control points), computed once."""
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
