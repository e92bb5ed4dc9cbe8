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
from tqdm.auto import tqdm

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.denoiser import denoiser_info
from motioncomp.sampling.steps import NoiseSource, StepContext, alpha_bar, ddpm_step, grid

DEFAULT_MCMC_STEPS = 10
DEFAULT_STEP_SCALE = 4.0
DEFAULT_LEVEL_FRACTION = 0.5  # default levels: 0 <= t < 0.5 T
DEFAULT_MAX_STEP = None
DEFAULT_STABLE = True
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


def default_levels(T: int) -> tuple[int, int]:
    """The default MCMC levels (0, ceil(DEFAULT_LEVEL_FRACTION·T) - 1): the less noisy levels."""
    return 0, max(math.ceil(DEFAULT_LEVEL_FRACTION * T) - 1, 0)


def _check_options(mcmc_steps: int, step_scale: float, levels, T: int, max_step) -> tuple[int, int]:
    if not isinstance(mcmc_steps, int) or mcmc_steps < 0:
        raise MotioncompError(f"ula mcmc_steps must be a non-negative integer, got {mcmc_steps!r}")
    if not (math.isfinite(step_scale) and step_scale > 0):
        raise MotioncompError(f"ula step_scale must be a positive number, got {step_scale}")
    if max_step is not None and not (math.isfinite(max_step) and max_step > 0):
        raise MotioncompError(f"ula max_step must be a positive number, got {max_step}")
    lo, hi = default_levels(T) if levels is None else (int(levels[0]), int(levels[1]))
    if not 0 <= lo <= hi <= T - 1:
        raise MotioncompError(f"ula levels must satisfy 0 <= lo <= hi <= {T - 1}, got {levels}")
    return lo, hi


def langevin_steps(ctx: StepContext, x: torch.Tensor, t: int, k: int, eta: float, noise: NoiseSource) -> torch.Tensor:
    """``k`` ULA steps at level ``t`` with step size ``eta`` on the denoiser's score."""
    inv_sigma = 1.0 / math.sqrt(1.0 - alpha_bar(ctx.schedule, t))
    kick = math.sqrt(2.0 * eta)
    for _ in range(k):
        x = x - (eta * inv_sigma) * ctx.eps(x, t) + kick * noise(x.shape)
    return x


def ula(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
        mcmc_steps: int = DEFAULT_MCMC_STEPS, step_scale: float = DEFAULT_STEP_SCALE,
        levels: tuple[int, int] | None = None, max_step: float | None = DEFAULT_MAX_STEP,
        stable: bool = DEFAULT_STABLE, progress: bool = False, precision: str = "fp32") -> torch.Tensor:
    """Annealed ULA from x_T over a grid of ``steps`` levels (default all T).

    At each grid level t with lo <= t <= hi (``levels``; default :func:`default_levels`), run
    ``mcmc_steps`` Langevin steps of size :func:`step_size` (``step_scale``·β_t, capped by
    ``max_step`` and, if ``stable``, by the curvature bound), then the ancestral step to the next level.
    """
    sched = denoiser.schedule
    lo, hi = _check_options(mcmc_steps, step_scale, levels, sched.T, max_step)
    ctx = StepContext(denoiser, obs, x_T.shape[0], x_T.device, "ula", precision)
    noise = NoiseSource(generator, x_T.device, x_T.dtype)
    x = x_T
    with torch.inference_mode():
        for i, (t, prev) in enumerate(tqdm(grid(ctx, steps), desc="ula", disable=not progress, leave=False)):
            if mcmc_steps and lo <= t <= hi:
                eta = step_size(denoiser, t, step_scale, max_step, stable)
                x = langevin_steps(ctx, x, t, mcmc_steps, eta, noise)
                ctx.record(f"step {i + 1} (t={t}, Langevin)", x)
            x = ddpm_step(ctx, x, t, prev, noise)
            ctx.record(f"step {i + 1} (t={t})", x)
    ctx.check()
    return x


def ula_settings(T: int, mcmc_steps: int = DEFAULT_MCMC_STEPS, step_scale: float = DEFAULT_STEP_SCALE,
                 levels: tuple[int, int] | None = None, max_step: float | None = DEFAULT_MAX_STEP,
                 stable: bool = DEFAULT_STABLE) -> dict:
    """The ULA options with defaults filled in and checked, as recorded in a composition's metadata."""
    lo, hi = _check_options(mcmc_steps, step_scale, levels, T, max_step)
    return {"mcmc_steps": mcmc_steps, "step_scale": step_scale, "levels": [lo, hi], "max_step": max_step,
            "stable": stable}
