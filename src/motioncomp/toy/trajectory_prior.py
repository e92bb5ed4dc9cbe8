"""A policy-like prior with an exact ε: trajectories whose coordinates x are Gaussian, for tests and measurements
of constraints without a trained network."""

from __future__ import annotations

import numpy as np
import torch

from motioncomp.diffusion.representation import Representation
from motioncomp.diffusion.schedule import Schedule


class GaussianTrajectories:
    """x ~ N(mean, s² I) in ``representation`` (the same for every q0); ε is exact at every level.

    Like a :class:`~motioncomp.diffusion.policy.Policy` it has ``representation``, ``event_shape`` and
    ``clip_range``, so constraint experts can be built for it.
    """

    def __init__(self, representation: Representation, mean: np.ndarray, s: float,
                 schedule: Schedule | None = None):
        self.representation, self.schedule = representation, schedule or Schedule()
        self.mean, self.s2 = torch.as_tensor(mean, dtype=torch.float32), float(s) ** 2
        self.event_shape, self.clip_range = tuple(self.mean.shape), representation.clip_range

    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """σ_t (x − √ᾱ_t μ) / (ᾱ_t s² + 1 − ᾱ_t): the exact ε of the diffused Gaussian."""
        a = self.schedule.alphas_cumprod.to(x.device)[t].float().view(-1, *([1] * (x.ndim - 1)))
        return (1 - a).sqrt() * (x - a.sqrt() * self.mean.to(x.device)) / (a * self.s2 + 1 - a)

    def energy(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """½‖x − √ᾱ_t μ‖² / (ᾱ_t s² + 1 − ᾱ_t) per sample (B,): the energy whose σ_t-scaled gradient is :meth:`eps`."""
        a = self.schedule.alphas_cumprod.to(x.device)[t].to(x.dtype).view(-1, *([1] * (x.ndim - 1)))
        r = (x - a.sqrt() * self.mean.to(x.device, x.dtype)).square() / (a * self.s2 + 1 - a)
        return 0.5 * r.flatten(1).sum(1)
