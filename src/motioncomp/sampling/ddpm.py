"""Ancestral (DDPM) sampling, as diffusers' ``DDPMScheduler.step`` with ``variance_type="fixed_small"``.

Written out with precomputed Python float coefficients (:func:`~motioncomp.sampling.steps.ddpm_step`):
with ``clip_sample`` set to the denoiser's ``clip_range`` it gives diffusers' result for the same
noise (tests/test_samplers.py). With steps < T it runs the respaced ancestral chain on the
trailing grid, as diffusers' DDPM with custom timesteps. Noise order: one draw per step with
non-zero variance, in step order.
"""

from __future__ import annotations

import torch
from tqdm.auto import tqdm

from motioncomp.sampling.steps import NoiseSource, StepContext, ddpm_step, grid


def ddpm(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
         progress: bool = False, precision: str = "fp32") -> torch.Tensor:
    """Ancestral (DDPM) sampling from x_T over ``steps`` levels (default: all T)."""
    ctx = StepContext(denoiser, obs, x_T.shape[0], x_T.device, "ddpm", precision)
    noise = NoiseSource(generator, x_T.device, x_T.dtype)
    x = x_T
    with torch.inference_mode():
        for i, (t, prev) in enumerate(tqdm(grid(ctx, steps), desc="ddpm", disable=not progress, leave=False)):
            x = ddpm_step(ctx, x, t, prev, noise)
            ctx.record(f"step {i + 1} (t={t})", x)
    ctx.check()
    return x
