"""The ε-prediction network of a policy: a DiT-1D read out as an x0 estimate, a v, an ε or an energy.

``forward(x, t, cond)`` always returns ε, so samplers and compositions see a plain ε-model; the
training loss is a weighted ε-MSE in every case (:mod:`motioncomp.diffusion.losses`). What differs
is what the DiT's output F means:

- ``direct``: ε = F.
- ``v``: ε = σ_t x_t + α_t F, with α_t = sqrt(ᾱ_t), σ_t = sqrt(1 - ᾱ_t), so F predicts
  v = α_t ε - σ_t x0 (Salimans & Ho 2022) and the implied estimate is x0 = α_t x_t - σ_t F.
- ``x0`` (default): ε = (x_t - α_t F) / σ_t, so F is the x0 estimate itself (as the Human Motion
  Diffusion Model predicts the clean motion). Its outputs stay near the smooth trajectories it was
  trained on even where the input is far from them, which is where a composition's state lies.
- ``energy``: a scalar energy E(x, t) = ½‖x‖² + (α_t/σ_t)⟨x, F(x, t)⟩ whose gradient is minus the
  score (as in Du et al.'s R3), so ε = σ_t ∇_x E = σ_t x + α_t ∇_x⟨x, F⟩: the ``v`` readout with F
  replaced by ∇_x⟨x, F⟩ (a fresh DiT again gives ε = σ_t x). :meth:`EpsModel.energy` returns E,
  which the Metropolis-adjusted samplers (:mod:`motioncomp.sampling.metropolis`) need; ε costs a
  backward pass through the DiT (a double backward in training).

Both ``v`` and ``x0`` bound the x0 estimate at high noise (-F and F, where a direct ε-model's
estimate is its ε error times 1/sqrt(ᾱ_t), ~2000 at t = T-1); for both a fresh DiT (F = 0) gives
the exact ε of data concentrated at x0 = 0. ``v`` is trained with ε-MSE / ᾱ_t (= v-MSE), ``x0``
with the v-MSE's weights clipped at 5 (``vclip``; :func:`motioncomp.diffusion.losses.loss_weights`).
In a ``v`` model's composition the experts hand back their off-data input as the x0 estimate at low noise, and the
blend keeps that input's jitter: why ``x0`` became the default, docs/history/benchmarks-log.md ("x0-prediction");
why ``v`` had replaced ``direct``: docs/measurements.md.
"""

from __future__ import annotations

import contextlib

import torch
from torch.nn.attention import SDPBackend, sdpa_kernel

from motioncomp.diffusion.defaults import (DEFAULT_PARAMETERISATION, LEGACY_PARAMETERISATION,  # noqa: F401
                                           PARAMETERISATIONS)
from motioncomp.diffusion.schedule import Schedule
from motioncomp.model.dit import DiT1D
from motioncomp.runtime.errors import MotioncompError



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

    def energy(self, x: torch.Tensor, t: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """E(x, t) per sample (B,) of an ``energy`` model; one-line error for the other parameterisations."""
        if self.parameterisation != "energy":
            raise MotioncompError(f"this policy predicts ε (parameterisation '{self.parameterisation}'); an energy "
                                  f"needs one trained with --parameterisation energy")
        ratio = (self.alpha[t] / self.sigma[t])[:, None, None]
        return (0.5 * x.square() + ratio * x * self.net(x, t, cond)).flatten(1).sum(1)

    def _energy_eps(self, x: torch.Tensor, t: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        create = torch.is_grad_enabled()  # training: keep the graph for the parameters' gradients
        # Flash attention has no double backward on CPU; the math kernel has.
        kernels = sdpa_kernel(SDPBackend.MATH) if create else contextlib.nullcontext()
        with torch.inference_mode(False), torch.enable_grad(), kernels:
            xg = x if create and x.requires_grad else x.detach().clone().requires_grad_(True)
            (grad,) = torch.autograd.grad(self.energy(xg, t, cond).sum(), xg, create_graph=create)
        return self.sigma[t][:, None, None] * (grad if create else grad.detach())

    def forward(self, x: torch.Tensor, t: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """ε for x (B, rows, dof) at steps t (B,) given cond, from the DiT's output under the parameterisation."""
        if self.parameterisation == "energy":
            return self._energy_eps(x, t, cond)
        f = self.net(x, t, cond)
        if self.parameterisation == "direct":
            return f
        if self.parameterisation == "x0":
            return (x - self.alpha[t][:, None, None] * f) / self.sigma[t][:, None, None]
        return self.sigma[t][:, None, None] * x + self.alpha[t][:, None, None] * f
