"""Repair a finished sample (SDEdit, Meng et al. 2022): noise it back to a fraction of the levels, denoise it again.

x_{t*} = √ᾱ_{t*} x0 + √(1 − ᾱ_{t*}) z at the first level t* of the trailing grid at or below ``fraction``·T, then
the ancestral (DDPM) steps from t* to the clean end under the given denoiser, typically the policy times
constraint experts with an end pin: what the raw sample shares with a collision-free one survives the noise, so
a motion that only grazes an obstacle is changed only as much as the guidance needs. The pin (if any) replaces
the raw sample's end rows before the noise is added. Noise order: z first, then one draw per step.
"""

from __future__ import annotations

import math

import torch
from tqdm.auto import tqdm

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.levels import Level, start
from motioncomp.sampling.steps import alpha_bar, ddpm_step_from_eps, grid


def repair_sample(denoiser, x0: torch.Tensor, *, obs: torch.Tensor | None, fraction: float, generator: torch.Generator,
                  steps: int | None = None, progress: bool = False) -> torch.Tensor:
    """``x0`` (n, *event_shape) noised to ``fraction`` ∈ (0, 1] of the levels and denoised by ``denoiser`` over the
    levels of the trailing grid of ``steps`` (default all T) below that; see the module docstring."""
    if not 0.0 < fraction <= 1.0:
        raise MotioncompError(f"repair fraction must be in (0, 1], got {fraction}")
    ctx, noise = start(denoiser, x0, obs, generator, "repair", "fp32")
    levels = [(t, prev) for t, prev in grid(ctx, steps) if t < math.ceil(fraction * ctx.schedule.T)]
    if not levels:
        raise MotioncompError(f"no level of a {steps or ctx.schedule.T}-step grid lies below {fraction:g} of T")
    a = alpha_bar(ctx.schedule, levels[0][0])
    x = math.sqrt(a) * ctx.project(x0) + math.sqrt(1.0 - a) * noise(x0.shape)
    with torch.inference_mode():
        for i, (t, prev) in enumerate(tqdm(levels, desc="repair", disable=not progress, leave=False)):
            x = ddpm_step_from_eps(ctx, x, ctx.eps(x, t), t, prev, noise)
            ctx.record(Level(i, t, prev, False).label(), x)
    ctx.check()
    return ctx.project(x)
