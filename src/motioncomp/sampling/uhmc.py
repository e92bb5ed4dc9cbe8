"""Annealed underdamped (unadjusted) HMC, after Du et al., "Reduce, Reuse, Recycle" (ICML 2023).

Like annealed ULA (:mod:`motioncomp.sampling.ula`) it lets each noise level equilibrate towards the
composed density q_t ∝ prod_i p_{i,t}^{w_i} before the ancestral step, but moves with momentum,
so a chain travels ~K·L·h instead of diffusing ~sqrt(K)·h. At every MCMC level t: a fresh
momentum v ~ N(0, I), then K times

    v <- γ v + sqrt(1 - γ²) ξ                      (partial refreshment, damping γ)
    L leapfrog steps of size h_t on the score s_t = -ε_comp(x, t) / sqrt(1 - ᾱ_t),

with no Metropolis test (a score needs no energy). h_t = sqrt(2 η_t), η_t the ULA step
(``step_scale``·β_t, capped at (1-ᾱ_t)/Σw), which keeps every leapfrog step inside its stability
limit 2/sqrt(curvature). The score at the end of a leapfrog step is the one the next step
starts from and the one the ancestral step uses, so an MCMC level costs 1 + K·L ε-evaluations
and every other level 1.

Defaults (K, L, γ, c, levels) were chosen by measurement on the analytic product: docs/samplers.md.
"""

from __future__ import annotations

import math

import torch

from motioncomp.sampling.levels import Level, annealed, start
from motioncomp.sampling.options import UhmcOptions
from motioncomp.sampling.steps import NoiseSource, StepContext, inv_sigma
from motioncomp.sampling.ula import step_size


def leapfrog_size(denoiser, t: int, step_scale: float) -> float:
    """h_t = sqrt(2 η_t), η_t the capped ULA step at level ``t``."""
    return math.sqrt(2.0 * step_size(denoiser, t, step_scale, None, True))


def underdamped_moves(ctx: StepContext, x: torch.Tensor, eps: torch.Tensor | None, t: int, k: int, leapfrog: int,
                      h: float, damping: float, noise: NoiseSource) -> tuple[torch.Tensor, torch.Tensor]:
    """``k`` partially refreshed leapfrog runs at level ``t``; returns (x, ε at x). ``eps``: ε at x if known."""
    s = inv_sigma(ctx.schedule, t)
    if eps is None:
        eps = ctx.eps(x, t)
    refresh = math.sqrt(1.0 - damping**2)
    v = noise(x.shape)
    for _ in range(k):
        v = damping * v + refresh * noise(x.shape)
        for _ in range(leapfrog):
            v = v - (0.5 * h * s) * eps
            x = ctx.hold(x + h * v, x)
            eps = ctx.eps(x, t)
            v = v - (0.5 * h * s) * eps
    return x, eps


def uhmc(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
         stats: dict | None = None, progress: bool = False, precision: str = "fp32", **options) -> torch.Tensor:
    """Annealed U-HMC from x_T over a grid of ``steps`` levels (default all T); see the module docstring.

    ``options``: :class:`~motioncomp.sampling.options.UhmcOptions`. At grid levels lo <= t <= hi (``levels``;
    default the less noisy quarter) run ``mcmc_steps`` refreshed leapfrog runs of ``leapfrog`` steps
    (:func:`underdamped_moves`), then the ancestral step. ``stats``, when given, receives ``evals_per_sample``.
    """
    o = UhmcOptions.of(options).resolve(denoiser.schedule.T)
    ctx, noise = start(denoiser, x_T, obs, generator, "uhmc", precision)

    def move(x: torch.Tensor, level: Level) -> tuple[torch.Tensor, torch.Tensor]:
        h = leapfrog_size(denoiser, level.t, o.step_scale)
        return underdamped_moves(ctx, x, None, level.t, o.mcmc_steps, o.leapfrog, h, o.damping, noise)

    x = annealed(ctx, x_T, steps, noise, move, o.mcmc_levels(), "U-HMC", progress)
    if stats is not None:
        stats["evals_per_sample"] = ctx.evals
    return x
