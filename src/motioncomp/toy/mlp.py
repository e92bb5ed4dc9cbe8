"""Small learned ε denoisers for the 2-D toy (Gaussian readout + MLP residual), trained on samples of one Gaussian."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import torch
import torch.nn as nn
from tqdm.auto import tqdm

from motioncomp.diffusion.schedule import Schedule, ScheduleConfig


class ToyMLP(nn.Module):
    """ε(x, t) = ε_G(x, t) + g(x, t)·r(x, t): a learned Gaussian's exact ε plus a gated MLP residual.

    A diffused Gaussian has ε_G(x, t) = sqrt(1-ᾱ_t) Σ_t⁻¹ (x - sqrt(ᾱ_t) μ), Σ_t = ᾱ_t L Lᵀ + (1-ᾱ_t) I:
    affine in x, with μ and L shared by all noise levels. The residual r, an MLP on [x, sin-cos
    features of t/T] whose last layer starts at zero, corrects it near the data; the gate
    g = exp(-m²/(2·gate_width²)), m the Mahalanobis distance of x under N(sqrt(ᾱ_t) μ, Σ_t), makes
    the model fall back to the Gaussian's score far from the data.

    The gate keeps compositions, which are evaluated far from every expert's data (the 1:1 blend
    of N((5,5), I) and N((-5,-5), I) lives at the origin), on the Gaussian's exact score there;
    ``docs/measurements.md`` has the numbers that led to this readout.
    """

    def __init__(self, dim: int = 2, hidden: int = 64, depth: int = 2, freqs: int = 8, T: int = 100,
                 alphas_cumprod: torch.Tensor | None = None, residual: bool = True, gate_width: float = 2.0):
        super().__init__()
        self.T = T
        self.dim = dim
        self.register_buffer("freqs", math.pi * 2.0 ** torch.arange(freqs, dtype=torch.float32) / 8, persistent=False)
        if alphas_cumprod is None:
            alphas_cumprod = Schedule(ScheduleConfig(num_train_timesteps=T)).alphas_cumprod
        self.register_buffer("abar", torch.as_tensor(alphas_cumprod, dtype=torch.float32), persistent=False)
        self.mu = nn.Parameter(torch.zeros(dim))
        self.chol = nn.Parameter(torch.eye(dim))
        layers, width = [], dim + 2 * freqs
        for _ in range(depth):
            layers += [nn.Linear(width, hidden), nn.SiLU()]
            width = hidden
        self.net = nn.Sequential(*layers, nn.Linear(width, dim))
        self.residual = residual
        self.gate_width = gate_width

    def _gaussian(self, x: torch.Tensor, t: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """ε_G(x, t) and the squared Mahalanobis distance of x under N(sqrt(ᾱ_t) μ, Σ_t), per sample."""
        L = torch.tril(self.chol)
        a = self.abar[:, None, None]  # Σ_t⁻¹ for all T levels at once (T small matrices), then pick rows
        prec = torch.linalg.inv(a * (L @ L.T) + (1 - a) * torch.eye(self.dim, device=x.device))[t]
        d = x - self.abar[t, None].sqrt() * self.mu
        z = torch.einsum("bij,bj->bi", prec, d)
        return (1 - self.abar[t, None]).sqrt() * z, (d * z).sum(-1)

    def forward(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """ε(x, t) for x (B, dim), integer t (B,)."""
        eps, maha2 = self._gaussian(x, t)
        if self.residual:
            phase = (t.float() / self.T)[:, None] * self.freqs
            gate = torch.exp(-maha2 / (2 * self.gate_width**2))[:, None]
            eps = eps + gate * self.net(torch.cat([x, phase.sin(), phase.cos()], dim=-1))
        return eps


TOY_CLIP = 10.0


class MLPDenoiser:
    """A trained :class:`ToyMLP` as an unconditional denoiser (``obs`` ignored).

    x0 estimates are clipped to ±``clip_range`` (the toy data lie well inside ±10): at t = T-1,
    1/sqrt(ᾱ) ≈ 2000 turns a small network error into a huge x0, and without the clip a rare
    sample escapes far from both experts (``docs/measurements.md``).
    """

    def __init__(self, model: ToyMLP, schedule: Schedule, clip_range: float | None = TOY_CLIP):
        self.model = model.eval().requires_grad_(False)
        self.schedule = schedule
        self.event_shape = (model.net[-1].out_features,)
        self.clip_range = clip_range
        self.signature = {"dof": self.event_shape[0], "schedule": schedule.config.to_dict(),
                          "representation": "identity"}

    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None = None) -> torch.Tensor:
        """The network's ε at (x, t); ``obs`` is ignored."""
        return self.model(x, t)


def train_toy_denoiser(mean: Sequence[float], std: float = 1.0, *, steps: int = 2000, batch_size: int = 512,
                       lr: float = 2e-3, seed: int = 0, schedule: Schedule | None = None,
                       gauss_lr: float = 1e-2, residual: bool = True, moment_init: bool = True,
                       progress: bool = False) -> MLPDenoiser:
    """Fit a :class:`ToyMLP` by ε-prediction on fresh samples of N(mean, std² I) at every step.

    ``moment_init`` starts μ and L at the first batch's mean and covariance Cholesky factor, then
    all parameters train jointly (``gauss_lr`` for μ, L; ``lr`` for the MLPs), so the residual,
    quicker to move than μ, does not absorb the offset to the data first (``docs/measurements.md``).
    ``residual=False`` leaves the pure Gaussian readout.
    """
    schedule = schedule or Schedule(ScheduleConfig())
    gen = torch.Generator().manual_seed(seed)
    mean_t = torch.as_tensor(np.asarray(mean, dtype=np.float32))
    dim = mean_t.numel()
    model = ToyMLP(dim=dim, T=schedule.T, alphas_cumprod=schedule.alphas_cumprod, residual=residual)
    for m in model.modules():  # re-draw nn.Linear's default init from our generator, not the global RNG
        if isinstance(m, nn.Linear):
            nn.init.kaiming_uniform_(m.weight, a=math.sqrt(5), generator=gen)
            bound = 1 / math.sqrt(m.in_features)
            nn.init.uniform_(m.bias, -bound, bound, generator=gen)
    nn.init.zeros_(model.net[-1].weight)  # the residual starts at zero: the Gaussian readout fits first
    nn.init.zeros_(model.net[-1].bias)

    def draw() -> torch.Tensor:
        return mean_t + std * torch.randn(batch_size, dim, generator=gen)

    if moment_init:  # start the readout at the first batch's moments, so the residual has nothing to absorb
        first = draw()
        with torch.no_grad():
            model.mu.copy_(first.mean(0))
            model.chol.copy_(torch.linalg.cholesky(torch.cov(first.T).reshape(dim, dim)))
    gauss = [model.mu, model.chol]
    rest = [p for p in model.parameters() if all(p is not g for g in gauss)]
    opt = torch.optim.Adam([{"params": gauss, "lr": gauss_lr}, {"params": rest}], lr=lr)
    sched_lr = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps)
    a = schedule.alphas_cumprod.to(torch.float32)
    for _ in tqdm(range(steps), desc="toy mlp", disable=not progress, leave=False):
        x0 = draw()
        t = torch.randint(0, schedule.T, (batch_size,), generator=gen)
        eps = torch.randn(batch_size, dim, generator=gen)
        at = a[t][:, None]
        loss = (model(at.sqrt() * x0 + (1 - at).sqrt() * eps, t) - eps).pow(2).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched_lr.step()
    return MLPDenoiser(model, schedule)
