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
from tqdm.auto import tqdm

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.steps import (NoiseSource, StepContext, check_levels, check_positive, ddpm_step_from_eps, grid,
                                       inv_sigma)
from motioncomp.sampling.ula import step_size

DEFAULT_MCMC_STEPS = 2
DEFAULT_LEAPFROG = 4
DEFAULT_STEP_SCALE = 4.0
DEFAULT_DAMPING = 0.9
DEFAULT_LEVEL_FRACTION = 0.25


def check_hmc_options(sampler: str, mcmc_steps: int, leapfrog: int, step_scale: float, damping: float) -> None:
    """One-line errors for bad underdamped-move options (counts >= 0 / > 0, step scale > 0, damping in [0, 1))."""
    check_positive(sampler, "mcmc_steps", mcmc_steps, integer=True, allow_zero=True)
    check_positive(sampler, "leapfrog", leapfrog, integer=True)
    check_positive(sampler, "step_scale", step_scale)
    check_positive(sampler, "damping", damping, allow_zero=True)
    if not damping < 1.0:
        raise MotioncompError(f"{sampler} damping must be in [0, 1), got {damping}")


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
            x = x + h * v
            eps = ctx.eps(x, t)
            v = v - (0.5 * h * s) * eps
    return x, eps


def uhmc(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
         mcmc_steps: int = DEFAULT_MCMC_STEPS, leapfrog: int = DEFAULT_LEAPFROG,
         step_scale: float = DEFAULT_STEP_SCALE, damping: float = DEFAULT_DAMPING,
         levels: tuple[int, int] | None = None, stats: dict | None = None, progress: bool = False,
         precision: str = "fp32") -> torch.Tensor:
    """Annealed U-HMC from x_T over a grid of ``steps`` levels (default all T); see the module docstring.

    At grid levels lo <= t <= hi (``levels``; default the less noisy half) run ``mcmc_steps`` refreshed
    leapfrog runs of ``leapfrog`` steps (:func:`underdamped_moves`), then the ancestral step. ``stats``,
    when given, receives ``evals_per_sample``.
    """
    check_hmc_options("uhmc", mcmc_steps, leapfrog, step_scale, damping)
    lo, hi = check_levels("uhmc", levels, denoiser.schedule.T, DEFAULT_LEVEL_FRACTION)
    ctx = StepContext(denoiser, obs, x_T.shape[0], x_T.device, "uhmc", precision)
    noise = NoiseSource(generator, x_T.device, x_T.dtype)
    x = x_T
    with torch.inference_mode():
        for i, (t, prev) in enumerate(tqdm(grid(ctx, steps), desc="uhmc", disable=not progress, leave=False)):
            eps = None
            if mcmc_steps and lo <= t <= hi:
                h = leapfrog_size(denoiser, t, step_scale)
                x, eps = underdamped_moves(ctx, x, None, t, mcmc_steps, leapfrog, h, damping, noise)
                ctx.record(f"step {i + 1} (t={t}, U-HMC)", x)
            x = ddpm_step_from_eps(ctx, x, ctx.eps(x, t) if eps is None else eps, t, prev, noise)
            ctx.record(f"step {i + 1} (t={t})", x)
    ctx.check()
    if stats is not None:
        stats["evals_per_sample"] = ctx.evals
    return x


def uhmc_settings(T: int, mcmc_steps: int = DEFAULT_MCMC_STEPS, leapfrog: int = DEFAULT_LEAPFROG,
                  step_scale: float = DEFAULT_STEP_SCALE, damping: float = DEFAULT_DAMPING,
                  levels: tuple[int, int] | None = None) -> dict:
    """The U-HMC options with defaults filled in and checked, as recorded in a composition's metadata."""
    check_hmc_options("uhmc", mcmc_steps, leapfrog, step_scale, damping)
    lo, hi = check_levels("uhmc", levels, T, DEFAULT_LEVEL_FRACTION)
    return {"mcmc_steps": mcmc_steps, "leapfrog": leapfrog, "step_scale": step_scale, "damping": damping,
            "levels": [lo, hi]}
