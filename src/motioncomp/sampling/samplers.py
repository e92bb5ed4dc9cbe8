"""Reverse-diffusion samplers for any :class:`~motioncomp.sampling.denoiser.Denoiser`: ``ddpm``, ``ddim``, ``ula``.

``sample`` draws x_T ~ N(0, I) from the generator and runs one sampler; the individual samplers
take x_T so they can be chained or tested with given noise. The formulas are diffusers' own
(``DDPMScheduler.step`` with ``variance_type="fixed_small"``; ``DDIMScheduler.step`` with
``timestep_spacing="trailing"``, ``set_alpha_to_one=True``), written out with precomputed Python
float coefficients: with ``clip_sample`` set to the denoiser's ``clip_range`` they give the same
result for the same noise (tests/test_samplers.py) at a fraction of the per-step overhead
(``bench_sampling``). Noise order: x_T first, then one draw per stochastic step in step order.

When steps < T, ``ddpm`` runs the respaced ancestral chain on the trailing grid (as diffusers'
DDPM with custom timesteps) and ``ddim`` steps from each grid point to the next one (diffusers
uses t - T//steps, which equals it whenever steps divides T).
"""

from __future__ import annotations

import math

import torch
from tqdm.auto import tqdm

from motioncomp.errors import MotioncompError
from motioncomp.sampling.steps import (
    NoiseSource,
    StepContext,
    alpha_bar,
    check_generator_and_n,
    check_precision,
    trailing_timesteps,
)

SAMPLERS = ("ddpm", "ddim", "ula")
DEFAULT_STEPS = {"ddim": 10}  # ddpm and ula default to every level (T)


def ddpm_coefficients(schedule, t: int, prev: int) -> tuple[float, float, float]:
    """(c_x0, c_xt, std) of the ancestral step t -> prev: x_prev = c_x0·x0 + c_xt·x_t + std·z."""
    a_t, a_p = alpha_bar(schedule, t), alpha_bar(schedule, prev)
    alpha = a_t / a_p
    beta = 1.0 - alpha
    c_x0 = math.sqrt(a_p) * beta / (1.0 - a_t)
    c_xt = math.sqrt(alpha) * (1.0 - a_p) / (1.0 - a_t)
    var = max((1.0 - a_p) / (1.0 - a_t) * beta, 1e-20)
    return c_x0, c_xt, (math.sqrt(var) if prev >= 0 else 0.0)


def ddpm_step(ctx: StepContext, x: torch.Tensor, t: int, prev: int, noise: NoiseSource) -> torch.Tensor:
    """One ancestral step t -> prev with the denoiser's ε (x0 estimate clipped)."""
    eps = ctx.eps(x, t)
    c_x0, c_xt, std = ddpm_coefficients(ctx.schedule, t, prev)
    out = c_x0 * ctx.x0(x, eps, t) + c_xt * x
    if std > 0:
        out = out + std * noise(x.shape)
    return out


def _grid(ctx: StepContext, steps: int | None) -> list[tuple[int, int]]:
    ts = trailing_timesteps(ctx.schedule.T, ctx.schedule.T if steps is None else int(steps))
    return list(zip(ts, ts[1:] + [-1]))


def ddpm(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
         progress: bool = False, precision: str = "fp32") -> torch.Tensor:
    """Ancestral (DDPM) sampling from x_T over ``steps`` levels (default: all T)."""
    ctx = StepContext(denoiser, obs, x_T.shape[0], x_T.device, "ddpm", precision)
    noise = NoiseSource(generator, x_T.device, x_T.dtype)
    x = x_T
    with torch.inference_mode():
        for i, (t, prev) in enumerate(tqdm(_grid(ctx, steps), desc="ddpm", disable=not progress, leave=False)):
            x = ddpm_step(ctx, x, t, prev, noise)
            ctx.record(f"step {i + 1} (t={t})", x)
    ctx.check()
    return x


def ddim(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
         eta: float = 0.0, progress: bool = False, precision: str = "fp32") -> torch.Tensor:
    """DDIM sampling on the trailing grid of ``steps`` levels (default 10); ``eta`` in [0, 1] adds DDPM-like noise."""
    if not (math.isfinite(eta) and 0.0 <= eta <= 1.0):
        raise MotioncompError(f"ddim eta must be in [0, 1], got {eta}")
    ctx = StepContext(denoiser, obs, x_T.shape[0], x_T.device, "ddim", precision)
    noise = NoiseSource(generator, x_T.device, x_T.dtype)
    x = x_T
    grid = _grid(ctx, DEFAULT_STEPS["ddim"] if steps is None else steps)
    with torch.inference_mode():
        for i, (t, prev) in enumerate(tqdm(grid, desc="ddim", disable=not progress, leave=False)):
            eps = ctx.eps(x, t)
            x0 = ctx.x0(x, eps, t)
            a_t, a_p = alpha_bar(ctx.schedule, t), alpha_bar(ctx.schedule, prev)
            std = eta * math.sqrt((1.0 - a_p) / (1.0 - a_t) * (1.0 - a_t / a_p))
            x = math.sqrt(a_p) * x0 + math.sqrt(max(1.0 - a_p - std**2, 0.0)) * eps
            if std > 0:
                x = x + std * noise(x.shape)
            ctx.record(f"step {i + 1} (t={t})", x)
    ctx.check()
    return x


def _event_shape(denoiser, event_shape) -> tuple[int, ...]:
    shape = event_shape if event_shape is not None else getattr(denoiser, "event_shape", None)
    if shape is None:
        raise MotioncompError("event_shape is unknown: pass event_shape=... (the denoiser has none)")
    return tuple(int(s) for s in shape)


def _device(denoiser, obs, device) -> torch.device:
    if device is not None:
        return torch.device(device)
    if isinstance(obs, torch.Tensor):
        return obs.device
    dev = getattr(denoiser, "device", None)
    return torch.device(dev) if dev is not None else torch.device("cpu")


def sample(denoiser, n: int, *, obs: torch.Tensor | None, sampler: str = "ddpm", steps: int | None = None,
           eta: float = 0.0, generator: torch.Generator, event_shape: tuple[int, ...] | None = None,
           device: str | torch.device | None = None, progress: bool = False, precision: str = "fp32",
           **sampler_options) -> torch.Tensor:
    """Draw ``n`` x0 samples (n, *event_shape) from ``denoiser`` with ``sampler`` (``ddpm``, ``ddim`` or ``ula``).

    ``obs`` is the (n, obs_dim) conditioning (or ``None``); it is moved to the device. ``steps``
    defaults to T for ddpm/ula and 10 for ddim. ``eta`` is DDIM's noise scale. Extra options go to
    the sampler (ula: ``mcmc_steps``, ``step_scale``, ``levels``; see ``motioncomp.sampling.langevin``).
    x_T and every later noise draw come from ``generator`` (CPU), so a seed fixes the result.
    ``precision`` is the network's: ``fp32`` (default) or ``bf16`` (autocast; see ``StepContext``).
    """
    check_generator_and_n(n)
    check_precision(precision)
    if sampler not in SAMPLERS:
        raise MotioncompError(f"unknown sampler '{sampler}' (valid: {', '.join(SAMPLERS)})")
    if sampler != "ddim" and eta != 0.0:
        raise MotioncompError(f"eta applies to the ddim sampler only (got eta={eta} with sampler '{sampler}')")
    if sampler != "ula" and sampler_options:
        raise MotioncompError(f"options {sorted(sampler_options)} apply to the ula sampler only, not '{sampler}'")
    dev = _device(denoiser, obs, device)
    if obs is not None:
        obs = torch.as_tensor(obs, dtype=torch.float32).to(dev)
        if obs.shape[0] != n:
            raise MotioncompError(f"obs has {obs.shape[0]} rows but n={n} samples were requested")
    x_T = NoiseSource(generator, dev)((n, *_event_shape(denoiser, event_shape)))
    if sampler == "ddpm":
        return ddpm(denoiser, x_T, obs=obs, generator=generator, steps=steps, progress=progress, precision=precision)
    if sampler == "ddim":
        return ddim(denoiser, x_T, obs=obs, generator=generator, steps=steps, eta=eta, progress=progress,
                    precision=precision)
    from motioncomp.sampling.langevin import ula

    return ula(denoiser, x_T, obs=obs, generator=generator, steps=steps, progress=progress, precision=precision,
               **sampler_options)
