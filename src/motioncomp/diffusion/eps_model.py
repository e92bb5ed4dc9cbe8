"""The ε-prediction network of a policy: a DiT-1D read out either directly or through a v-parameterisation.

``forward(x, t, cond)`` always returns ε, so samplers and compositions see a plain ε-model; the
training loss is a weighted ε-MSE in both cases (:mod:`motioncomp.diffusion.losses`). What differs is what the DiT's output F means:

- ``direct``: ε = F.
- ``v`` (default): ε = σ_t x_t + α_t F, with α_t = sqrt(ᾱ_t), σ_t = sqrt(1 - ᾱ_t), so F predicts
  v = α_t ε - σ_t x0 (Salimans & Ho 2022) and the implied estimate is x0 = α_t x_t - σ_t F.

The ``v`` default bounds the x0 estimate at high noise (-F, where a direct ε-model's estimate is
its ε error times 1/sqrt(ᾱ_t), ~2000 at t = T-1); a fresh DiT outputs F = 0, i.e. ε = σ_t x_t, the
exact ε of data concentrated at x0 = 0. It is trained with the matching loss
(:func:`motioncomp.diffusion.losses.loss_weights`: ε-MSE / ᾱ_t = v-MSE). Measurements that chose
it: docs/core-measurements.md.
"""

from __future__ import annotations

import torch

from motioncomp.diffusion.schedule import Schedule
from motioncomp.errors import MotioncompError
from motioncomp.model.dit import DiT1D

PARAMETERISATIONS = ("v", "direct")
DEFAULT_PARAMETERISATION = "v"  # what new runs train (TrainConfig) and EpsModel builds by default
# What a config.json without a "parameterisation" field was trained with (runs from before the field existed).
LEGACY_PARAMETERISATION = "direct"


class EpsModel(torch.nn.Module):
    """``forward(x (B,L,dof), t (B,) long, cond (B,dof)) -> ε (B,L,dof)`` around a :class:`DiT1D` ``net``."""

    def __init__(self, net: DiT1D, schedule: Schedule, parameterisation: str = DEFAULT_PARAMETERISATION):
        super().__init__()
        if parameterisation not in PARAMETERISATIONS:
            raise MotioncompError(f"unknown parameterisation '{parameterisation}' (valid: {', '.join(PARAMETERISATIONS)})")
        self.net = net
        self.config = net.config
        self.parameterisation = parameterisation
        ab = schedule.alphas_cumprod
        self.register_buffer("alpha", ab.sqrt().float(), persistent=False)
        self.register_buffer("sigma", (1 - ab).sqrt().float(), persistent=False)

    def forward(self, x: torch.Tensor, t: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        f = self.net(x, t, cond)
        if self.parameterisation == "direct":
            return f
        return self.sigma[t][:, None, None] * x + self.alpha[t][:, None, None] * f
