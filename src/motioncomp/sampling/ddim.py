"""DDIM sampling, as diffusers' ``DDIMScheduler.step`` with ``timestep_spacing="trailing"``, ``set_alpha_to_one=True``.

Steps from each point of the trailing grid to the next one (diffusers uses t - T//steps, which
equals it whenever steps divides T). With ``clip_sample`` set to the denoiser's ``clip_range`` it
gives diffusers' result for the same noise (tests/test_samplers.py). ``eta`` in [0, 1] scales the
added noise (0: deterministic given x_T; 1: DDPM-like), one draw per step when eta > 0.
"""

from __future__ import annotations

import math

import torch

from motioncomp.sampling.levels import Level, run_levels, start
from motioncomp.sampling.options import DdimOptions
from motioncomp.sampling.steps import alpha_bar

DEFAULT_STEPS = 10


def ddim(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
         progress: bool = False, precision: str = "fp32", **options) -> torch.Tensor:
    """DDIM sampling on the trailing grid of ``steps`` levels (default 10); ``options``: ``eta`` in [0, 1], which
    adds DDPM-like noise (:class:`~motioncomp.sampling.options.DdimOptions`)."""
    eta = DdimOptions.of(options).eta
    ctx, noise = start(denoiser, x_T, obs, generator, "ddim", precision)

    def step(x: torch.Tensor, level: Level) -> torch.Tensor:
        eps = ctx.eps(x, level.t)
        x0 = ctx.x0(x, eps, level.t, final=level.final)
        a_t, a_p = alpha_bar(ctx.schedule, level.t), alpha_bar(ctx.schedule, level.prev)
        if ctx.pin is not None:  # x_t stays consistent with the pinned x0 (motioncomp.sampling.pin)
            eps = ctx.pin.eps_for(x, x0, eps, a_t)
        std = eta * math.sqrt((1.0 - a_p) / (1.0 - a_t) * (1.0 - a_t / a_p))
        x = math.sqrt(a_p) * x0 + math.sqrt(max(1.0 - a_p - std**2, 0.0)) * eps
        return x + std * noise(x.shape) if std > 0 else x

    return run_levels(ctx, x_T, DEFAULT_STEPS if steps is None else steps, step, progress=progress)
