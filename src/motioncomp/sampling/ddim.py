"""DDIM sampling, as diffusers' ``DDIMScheduler.step`` with ``timestep_spacing="trailing"``, ``set_alpha_to_one=True``.

Steps from each point of the trailing grid to the next one (diffusers uses t - T//steps, which
equals it whenever steps divides T). With ``clip_sample`` set to the denoiser's ``clip_range`` it
gives diffusers' result for the same noise (tests/test_samplers.py). ``eta`` in [0, 1] scales the
added noise (0: deterministic given x_T; 1: DDPM-like), one draw per step when eta > 0.
"""

from __future__ import annotations

import math

import torch
from tqdm.auto import tqdm

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.steps import NoiseSource, StepContext, alpha_bar, grid

DEFAULT_STEPS = 10


def ddim(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
         eta: float = 0.0, progress: bool = False, precision: str = "fp32") -> torch.Tensor:
    """DDIM sampling on the trailing grid of ``steps`` levels (default 10); ``eta`` in [0, 1] adds DDPM-like noise."""
    if not (math.isfinite(eta) and 0.0 <= eta <= 1.0):
        raise MotioncompError(f"ddim eta must be in [0, 1], got {eta}")
    ctx = StepContext(denoiser, obs, x_T.shape[0], x_T.device, "ddim", precision)
    noise = NoiseSource(generator, x_T.device, x_T.dtype)
    x = x_T
    with torch.inference_mode():
        levels = grid(ctx, DEFAULT_STEPS if steps is None else steps)
        for i, (t, prev) in enumerate(tqdm(levels, desc="ddim", disable=not progress, leave=False)):
            eps = ctx.eps(x, t)
            x0 = ctx.x0(x, eps, t, final=prev < 0)
            a_t, a_p = alpha_bar(ctx.schedule, t), alpha_bar(ctx.schedule, prev)
            std = eta * math.sqrt((1.0 - a_p) / (1.0 - a_t) * (1.0 - a_t / a_p))
            x = math.sqrt(a_p) * x0 + math.sqrt(max(1.0 - a_p - std**2, 0.0)) * eps
            if std > 0:
                x = x + std * noise(x.shape)
            ctx.record(f"step {i + 1} (t={t})", x)
    ctx.check()
    return x
