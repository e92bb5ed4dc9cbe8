"""Ancestral (DDPM) sampling, as diffusers' ``DDPMScheduler.step`` with ``variance_type="fixed_small"``.

Written out with precomputed Python float coefficients (:func:`~motioncomp.sampling.steps.ddpm_step_from_eps`):
with ``clip_sample`` set to the denoiser's ``clip_range`` it gives diffusers' result for the same
noise (tests/test_samplers.py). With steps < T it runs the respaced ancestral chain on the
trailing grid, as diffusers' DDPM with custom timesteps. Noise order: one draw per step with
non-zero variance, in step order.
"""

from __future__ import annotations

import torch

from motioncomp.sampling.levels import annealed, start
from motioncomp.sampling.options import DdpmOptions


def ddpm(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
         progress: bool = False, precision: str = "fp32", **options) -> torch.Tensor:
    """Ancestral (DDPM) sampling from x_T over ``steps`` levels (default: all T); ``options``: none
    (:class:`~motioncomp.sampling.options.DdpmOptions`)."""
    DdpmOptions.of(options)
    ctx, noise = start(denoiser, x_T, obs, generator, "ddpm", precision)
    return annealed(ctx, x_T, steps, noise, progress=progress)
