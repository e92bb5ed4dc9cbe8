"""Draw samples from any :class:`~motioncomp.sampling.denoiser.Denoiser` with a registered sampler.

:func:`sample` draws x_T ~ N(0, I) from the generator and runs the sampler that
:data:`~motioncomp.sampling.registry.SAMPLERS` names: ``ddpm``, ``ddim``, ``ula``, ``uhmc`` and ``smc``
(each in the module of its name), ``mala`` and ``hmc`` (both in ``metropolis``, for energy-parameterised
denoisers). Noise order: x_T first, then the sampler's own draws in step order, all from one CPU
generator, so a seed fixes the result on any device.
"""

from __future__ import annotations

import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.denoiser import denoiser_info
from motioncomp.sampling.registry import check_options
from motioncomp.sampling.steps import NoiseSource, check_generator_and_n, check_precision, clamp_to


def _event_shape(denoiser, event_shape) -> tuple[int, ...]:
    shape = event_shape if event_shape is not None else denoiser_info(denoiser).event_shape
    if shape is None:
        raise MotioncompError("event_shape is unknown: pass event_shape=... (the denoiser has none)")
    return tuple(int(s) for s in shape)


def _device(denoiser, obs, device) -> torch.device:
    if device is not None:
        return torch.device(device)
    if isinstance(obs, torch.Tensor):
        return obs.device
    dev = denoiser_info(denoiser).device
    return torch.device(dev) if dev is not None else torch.device("cpu")


def sample(denoiser, n: int, *, obs: torch.Tensor | None, sampler: str = "ddpm", steps: int | None = None,
           generator: torch.Generator, event_shape: tuple[int, ...] | None = None,
           device: str | torch.device | None = None, progress: bool = False, precision: str = "fp32",
           stats: dict | None = None, **sampler_options) -> torch.Tensor:
    """Draw ``n`` x0 samples (n, *event_shape) from ``denoiser`` with the registered ``sampler``.

    ``obs`` is the (n, obs_dim) conditioning (or ``None``); it is moved to the device. ``steps``
    defaults to 10 for ddim and to T for every other sampler. ``sampler_options`` go to the sampler,
    which must accept them: the fields of its options dataclass (``Sampler.options``,
    :mod:`motioncomp.sampling.options`; ddim: ``eta``; ula: ``mcmc_steps``, ``step_scale``, ``levels``,
    ``max_step``, ``stable``; ...). x_T and every later noise draw
    come from ``generator`` (CPU). ``precision`` is the network's: ``fp32`` (default) or ``bf16``
    (autocast; see ``StepContext``). ``stats``, when given, is filled by samplers that record statistics
    (``Sampler.records_stats``: ε-evaluations per sample, acceptance rates, ESS traces) and left alone by the others.
    A denoiser with an end ``pin`` (:mod:`motioncomp.sampling.pin`) returns samples whose last rows are its goals.
    """
    check_generator_and_n(n)
    check_precision(precision)
    options = dict(sampler_options)
    entry = check_options(sampler, options)
    run = entry.function()
    if stats is not None and entry.records_stats:
        options["stats"] = stats
    dev = _device(denoiser, obs, device)
    if obs is not None:
        obs = torch.as_tensor(obs, dtype=torch.float32).to(dev)
        if obs.shape[0] != n:
            raise MotioncompError(f"obs has {obs.shape[0]} rows but n={n} samples were requested")
    x_T = NoiseSource(generator, dev)((n, *_event_shape(denoiser, event_shape)))
    x = run(denoiser, x_T, obs=obs, generator=generator, steps=steps, progress=progress, precision=precision,
            **options)
    info = denoiser_info(denoiser)
    x = x if info.x0_bounds is None or obs is None else clamp_to(x, info.x0_bounds(obs))
    return x if info.pin is None else info.pin.apply(x)
