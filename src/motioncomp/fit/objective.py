"""The fitting objective: MMD between a composition's samples and the demonstrations, with common random numbers.

For candidate weights w the composition of the denoisers is sampled ``samples_per_state`` times
at each demonstration's own conditioning (its initial state), always from a generator seeded with
the same ``seed``: every candidate sees the same x_T and the same per-step noise, so the
objective is a smooth function of w and two candidates differ only by their weights. The MMD is
the unbiased MMD^2 with the MMD-FK kernel (:func:`motioncomp.metrics.mmd.kernel_gram`) on
features that ``features`` computes from the samples (FK control-point paths for policies, the
points themselves for 2-D toys); the demonstrations' Gram matrix is computed once.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import torch

from motioncomp.metrics.mmd import DEFAULT_GAMMA, kernel_gram, mmd_from_grams
from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.composition import Composition
from motioncomp.sampling.samplers import sample

WORST = 2.0  # MMD^2 <= 2 for a kernel with values in [0, 1]
Features = Callable[[torch.Tensor], np.ndarray]  # samples x0 (n, *event) -> kernel features (n, M, D)


class CRNObjective:
    """``objective(weights) -> MMD^2`` of the composition's samples to the demonstrations (module docstring).

    ``demo_features`` (k, M, D) are the demonstrations' kernel features (k >= 2); ``obs`` holds the
    conditioning of every sample, (n, obs_dim), or is None for unconditional denoisers (then
    ``n`` samples are drawn); ``precision`` is the networks' (``fp32`` or ``bf16``). Each call is recorded in :attr:`trace` as ``{"weights", "mmd_fk"}``
    with the composition's normalised weights.
    """

    def __init__(self, denoisers: Sequence, demo_features: np.ndarray, features: Features, *, mode: str,
                 obs: torch.Tensor | None = None, n: int | None = None, sampler: str = "ddpm",
                 steps: int | None = 10, seed: int = 0, gamma: float = DEFAULT_GAMMA,
                 names: Sequence[str] | None = None, precision: str = "fp32"):
        self.denoisers, self.names = list(denoisers), names
        Composition(self.denoisers, [1.0] * len(self.denoisers), mode, names=names)  # compatibility, mode
        if demo_features.shape[0] < 2:
            raise MotioncompError(f"fitting needs at least 2 demonstrations, got {demo_features.shape[0]}")
        self.n = int(obs.shape[0]) if obs is not None else int(n or 0)
        if self.n < 2:
            raise MotioncompError(f"the objective needs at least 2 samples per candidate, got {self.n}")
        self.demo_features, self.features, self.obs = np.asarray(demo_features, np.float64), features, obs
        self.mode, self.sampler, self.steps, self.seed, self.gamma = mode, sampler, steps, int(seed), float(gamma)
        self.precision = precision
        self.Kyy = kernel_gram(self.demo_features, self.demo_features, gamma)
        self.trace: list[dict] = []

    def composition(self, weights: Sequence[float]) -> Composition:
        """The composition of the denoisers with ``weights`` (validated and, in blend mode, normalised)."""
        return Composition(self.denoisers, weights, self.mode, names=self.names)

    def draw(self, weights: Sequence[float]) -> torch.Tensor:
        """The samples of the composition with ``weights``, from the common noise."""
        comp = self.composition(weights)
        generator = torch.Generator().manual_seed(self.seed)
        return sample(comp, self.n, obs=self.obs, sampler=self.sampler, steps=self.steps, generator=generator,
                      event_shape=comp.event_shape, precision=self.precision)

    def __call__(self, weights: Sequence[float]) -> float:
        """MMD^2 of the composition with ``weights`` to the demonstrations; appended to :attr:`trace`."""
        comp_weights = self.composition(weights).weights
        F = np.asarray(self.features(self.draw(weights)), np.float64)
        if np.isfinite(F).all():
            value = mmd_from_grams(kernel_gram(F, F, self.gamma), self.Kyy,
                                   kernel_gram(F, self.demo_features, self.gamma))
        else:  # a diverged composition: the bound of MMD^2 for a kernel in [0, 1]
            value = WORST
        self.trace.append({"weights": [float(w) for w in comp_weights], "mmd_fk": float(value)})
        return float(value)
