"""Small learned ε-MLP denoisers for the 2-D toy, trained on samples of one Gaussian (seconds on a CPU)."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import torch
import torch.nn as nn
from tqdm.auto import tqdm

from motioncomp.diffusion.schedule import Schedule, ScheduleConfig


class ToyMLP(nn.Module):
    """ε(x, t): an MLP on [x, sin-cos features of t/T]."""

    def __init__(self, dim: int = 2, hidden: int = 64, depth: int = 2, freqs: int = 8, T: int = 100):
        super().__init__()
        self.T = T
        self.register_buffer("freqs", math.pi * 2.0 ** torch.arange(freqs, dtype=torch.float32) / 8, persistent=False)
        layers, width = [], dim + 2 * freqs
        for _ in range(depth):
            layers += [nn.Linear(width, hidden), nn.SiLU()]
            width = hidden
        self.net = nn.Sequential(*layers, nn.Linear(width, dim))

    def forward(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        phase = (t.float() / self.T)[:, None] * self.freqs
        return self.net(torch.cat([x, phase.sin(), phase.cos()], dim=-1))


TOY_CLIP = 10.0


class MLPDenoiser:
    """A trained :class:`ToyMLP` as an unconditional denoiser (``obs`` ignored).

    x0 estimates are clipped to ±``clip_range`` (the toy data lie well inside ±10): at t = T-1,
    1/sqrt(ᾱ) ≈ 2000 turns a small network error into a huge x0, and without the clip about one
    sample in a few thousand escapes (measured: max distance 23 instead of ~4 in 4000 samples).
    """

    def __init__(self, model: ToyMLP, schedule: Schedule, clip_range: float | None = TOY_CLIP):
        self.model = model.eval().requires_grad_(False)
        self.schedule = schedule
        self.event_shape = (model.net[-1].out_features,)
        self.clip_range = clip_range
        self.signature = {"dof": self.event_shape[0], "schedule": schedule.config.to_dict(),
                          "representation": "identity"}

    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None = None) -> torch.Tensor:
        return self.model(x, t)


def train_toy_denoiser(mean: Sequence[float], std: float = 1.0, *, steps: int = 2000, batch_size: int = 512,
                       lr: float = 2e-3, seed: int = 0, schedule: Schedule | None = None,
                       progress: bool = False) -> MLPDenoiser:
    """Fit a :class:`ToyMLP` by ε-prediction on fresh samples of N(mean, std² I) at every step."""
    schedule = schedule or Schedule(ScheduleConfig())
    gen = torch.Generator().manual_seed(seed)
    mean_t = torch.as_tensor(np.asarray(mean, dtype=np.float32))
    dim = mean_t.numel()
    model = ToyMLP(dim=dim, T=schedule.T)
    for m in model.modules():  # re-draw nn.Linear's default init from our generator, not the global RNG
        if isinstance(m, nn.Linear):
            nn.init.kaiming_uniform_(m.weight, a=math.sqrt(5), generator=gen)
            bound = 1 / math.sqrt(m.in_features)
            nn.init.uniform_(m.bias, -bound, bound, generator=gen)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    sched_lr = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps)
    a = schedule.alphas_cumprod.to(torch.float32)
    for _ in tqdm(range(steps), desc="toy mlp", disable=not progress, leave=False):
        x0 = mean_t + std * torch.randn(batch_size, dim, generator=gen)
        t = torch.randint(0, schedule.T, (batch_size,), generator=gen)
        eps = torch.randn(batch_size, dim, generator=gen)
        at = a[t][:, None]
        loss = (model(at.sqrt() * x0 + (1 - at).sqrt() * eps, t) - eps).pow(2).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched_lr.step()
    return MLPDenoiser(model, schedule)
