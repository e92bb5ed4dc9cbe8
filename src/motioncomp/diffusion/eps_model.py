"""The ε-prediction network of a policy: a DiT-1D read out either directly or through a v-parameterisation.

``forward(x, t, cond)`` always returns ε, so samplers and compositions see a plain ε-model; the
training loss is the ε-MSE in both cases. What differs is what the DiT's output F means:

- ``direct``: ε = F.
- ``v`` (default): ε = σ_t x_t + α_t F, with α_t = sqrt(ᾱ_t), σ_t = sqrt(1 - ᾱ_t), so F predicts
  v = α_t ε - σ_t x0 (Salimans & Ho 2022) and the implied estimate is x0 = α_t x_t - σ_t F.

Why ``v``: with T = 100 and ``squaredcos_cap_v2``, α_{T-1} ≈ 5e-4, so a direct ε-model's x0
estimate x0 = (x_t - σ_t ε) / α_t at the first reverse steps is its ε error times ~2000: pure
noise, which the sampler clips to ±clip_range and then carries into x_{t-1}. Under ``v`` the x0
estimate at high noise is -F, bounded by what the network learned, and at low noise ε ≈ F as
before. A fresh DiT outputs F = 0, i.e. ε = σ_t x_t: the exact ε of data concentrated at x0 = 0.
Trained with the matching loss (``train.loss_weights``: ε-MSE / ᾱ_t = v-MSE).

Measured on reach+x|reach+y (cpu preset, 1500 steps, DDPM at the 50 held-out q0, 800 samples;
the training split is 52.8% reach+x, the paired noise floor of MMD-FK is -0.007):

=========================  ==========  ===============  ===============
model, loss                 MMD-FK      reach+x share    DDIM-20 MMD-FK
=========================  ==========  ===============  ===============
direct ε, ε-MSE (clip 8)    +0.039      62.6%            +0.20
direct ε, ε-MSE (clip 4)    +0.005      58.6%            +0.034
v, ε-MSE                    +0.002      41.7%            +0.020
v, v-MSE (the default)      -0.007      53.5%            -0.006
=========================  ==========  ===============  ===============

(Replacing a direct model's first three x0 estimates by 0 also removed its excess MMD and mode
bias, which is how the first steps were found to be the cause.)
"""

from __future__ import annotations

import torch

from motioncomp.diffusion.schedule import Schedule
from motioncomp.errors import MotioncompError
from motioncomp.model.dit import DiT1D

PARAMETERISATIONS = ("v", "direct")


class EpsModel(torch.nn.Module):
    """``forward(x (B,L,dof), t (B,) long, cond (B,dof)) -> ε (B,L,dof)`` around a :class:`DiT1D` ``net``."""

    def __init__(self, net: DiT1D, schedule: Schedule, parameterisation: str = "v"):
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
