"""Annealed unadjusted Langevin (ULA) sampling, after Du et al., "Reduce, Reuse, Recycle" (ICML 2023).

Reverse diffusion with a composed ε does not sample the product of the experts: the product of
the diffused marginals is not the diffusion of the product. Annealed MCMC fixes this by letting
each noise level equilibrate to the composed density q_t ∝ prod_i p_{i,t}^{w_i} before moving on.
At every level t of the grid (MCMC levels only): K Langevin steps

    x <- x + η_t · s_t(x) + sqrt(2 η_t) · ξ,   s_t = -ε_comp(x, t) / sqrt(1 - ᾱ_t),   η_t = c · β_t,

then the ancestral (DDPM) step to the next level. Costs (K + 1) ε-evaluations per MCMC level.

The step is capped at 1 / (curvature bound) (``stable=True``, :func:`step_size`): -∇² log p_t ≼
I/(1-ᾱ_t) for any diffused density, so η_t ≤ (1-ᾱ_t) / Σ_{w_i>0} w_i never overshoots; on the last
levels at a quarter of it, which keeps the discretisation's variance inflation in the stiffest
directions at 14% where the sample is finished. Without the cap, η = c·β_t
diverges at the top levels (β_99 = 0.999 on squaredcos_cap_v2: K=20, c=4 gives NaN) and, with
c·Σw > 2 at t = 0 (β_0 = 1 - ᾱ_0), in any direction where the data have (near) zero variance,
which trajectory data have plenty of.

Defaults: K = 10, c = 4, levels = the less noisy half (t < T/2), cap on; how they were chosen:
docs/measurements.md.
"""

from __future__ import annotations

import math

import torch

from motioncomp.sampling.denoiser import denoiser_info
from motioncomp.sampling.levels import Level, annealed, start
from motioncomp.sampling.options import UlaOptions
from motioncomp.sampling.steps import NoiseSource, StepContext, alpha_bar

# On the last levels (t < FINAL_LEVEL_FRACTION·T) the step takes at most STIFF_FRACTION of 1 / curvature
# bound, elsewhere all of it (docs/samplers.md, "the step cap in stiff directions").
STIFF_FRACTION = 0.25
FINAL_LEVEL_FRACTION = 0.05


def curvature_bound(denoiser, t: int) -> float:
    """Upper bound on the largest eigenvalue of -∇² log q_t for the composed density.

    A diffused density p_t = p_0 * N(0, (1-ᾱ_t) I) satisfies -∇² log p_t ≼ I / (1-ᾱ_t), so a
    composition with weights w_i has curvature at most Σ_{w_i > 0} w_i / (1-ᾱ_t). Data on a
    low-dimensional manifold (trajectories) reaches this bound in its degenerate directions.
    """
    mass = denoiser_info(denoiser).positive_weight_sum
    return mass / (1.0 - alpha_bar(denoiser.schedule, t))


def step_size(denoiser, t: int, step_scale: float, max_step: float | None, stable: bool) -> float:
    """η_t = step_scale·β_t, capped at ``max_step`` and, when ``stable``, at κ / curvature bound.

    κ = 1 (no overshoot), except on the last levels, t < ``FINAL_LEVEL_FRACTION``·T, where κ =
    ``STIFF_FRACTION``: in a direction whose curvature is at the bound (data without spread there, most
    directions of a smooth trajectory) ULA's stationary variance is the target's times 1 / (1 - κ/2),
    2x at κ = 1, and what the last levels leave there stays in the sample as jerk.
    """
    eta = step_scale * float(denoiser.schedule.betas[t])
    if max_step is not None:
        eta = min(eta, max_step)
    if stable:
        final = t < math.ceil(FINAL_LEVEL_FRACTION * denoiser.schedule.T)
        eta = min(eta, (STIFF_FRACTION if final else 1.0) / curvature_bound(denoiser, t))
    return eta


def langevin_steps(ctx: StepContext, x: torch.Tensor, t: int, k: int, eta: float, noise: NoiseSource) -> torch.Tensor:
    """``k`` ULA steps at level ``t`` with step size ``eta`` on the denoiser's score."""
    inv_sigma = 1.0 / math.sqrt(1.0 - alpha_bar(ctx.schedule, t))
    kick = math.sqrt(2.0 * eta)
    for _ in range(k):
        x = ctx.hold(x - (eta * inv_sigma) * ctx.eps(x, t) + kick * noise(x.shape), x)
    return x


def ula(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
        progress: bool = False, precision: str = "fp32", **options) -> torch.Tensor:
    """Annealed ULA from x_T over a grid of ``steps`` levels (default all T); ``options``:
    :class:`~motioncomp.sampling.options.UlaOptions`.

    At each grid level t with lo <= t <= hi (``levels``; default the less noisy half), run
    ``mcmc_steps`` Langevin steps of size :func:`step_size` (``step_scale``·β_t, capped by
    ``max_step`` and, if ``stable``, by the curvature bound), then the ancestral step to the next level.
    """
    o = UlaOptions.of(options).resolve(denoiser.schedule.T)
    ctx, noise = start(denoiser, x_T, obs, generator, "ula", precision)

    def move(x: torch.Tensor, level: Level) -> tuple[torch.Tensor, None]:
        eta = step_size(denoiser, level.t, o.step_scale, o.max_step, o.stable)
        return langevin_steps(ctx, x, level.t, o.mcmc_steps, eta, noise), None

    return annealed(ctx, x_T, steps, noise, move, o.mcmc_levels(), "Langevin", progress)
