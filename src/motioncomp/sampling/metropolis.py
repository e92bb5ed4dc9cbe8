"""Metropolis-adjusted annealed MCMC on energy-parameterised denoisers: ``mala`` and ``hmc``, after Du et al.,
"Reduce, Reuse, Recycle" (ICML 2023).

An energy model gives E_t(x) with score -∇E_t (``energy(x, t, obs) -> (B,)``; for policies:
``--parameterisation energy``, :mod:`motioncomp.diffusion.eps_model`; a composition's energy is
Σ_i w_i E_i). Knowing E lets each MCMC move be accepted or rejected so that the level's composed
density is left exactly invariant, which ULA/U-HMC only approximate:

- ``mala``: K Langevin proposals x' = x - η ∇E + sqrt(2η) ξ per level, accepted with probability
  min(1, exp(E(x) - E(x') + log q(x|x') - log q(x'|x)));
- ``hmc``: fresh momentum per level, K times partial refreshment (damping γ) and L leapfrog steps,
  accepted on the change of E + ½‖v‖²; a rejection flips the momentum (generalised HMC).

Step sizes as ULA / U-HMC (η_t = step_scale·β_t capped at cap_scale·(1-ᾱ_t)/Σw, h_t = sqrt(2 η_t));
the acceptance test allows cap_scale > 1, past the unadjusted samplers' no-overshoot cap. One
evaluation of E and ∇E counts as one ε-evaluation (it costs about a forward and a backward pass).
After each MCMC level the step factor is multiplied by exp(2 (acceptance − 0.6)), never above 1
(:func:`adapt_step`): on the 2-D products acceptance stays above 0.9 and nothing changes; in the
stiff directions of trajectory space the capped step is rejected every time (0% on the FR3
policies) until the factor has shrunk. Acceptance and step factor per MCMC level go to ``stats``.
"""

from __future__ import annotations

import math

import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.levels import Level, annealed, start
from motioncomp.sampling.options import HmcOptions, MalaOptions
from motioncomp.sampling.registry import energy_kind
from motioncomp.sampling.steps import StepContext, inv_sigma
from motioncomp.sampling.ula import curvature_bound

# The step shrinks after a level whose acceptance fell below this (never grows past the capped step).
TARGET_ACCEPTANCE = 0.6


def require_energy(denoiser, sampler: str) -> None:
    """One-line error unless every expert of ``denoiser`` is energy-parameterised, or when its end is pinned."""
    if getattr(denoiser, "pin", None) is not None:
        raise MotioncompError(f"{sampler} cannot pin the end (its accept/reject test would need the pinned rows "
                              "out of its proposals); use ddpm, ddim, ula, uhmc or smc, or --end free")
    for leaf in getattr(denoiser, "leaves", [denoiser]):
        if (kind := energy_kind(leaf)) != "energy":
            raise MotioncompError(f"{sampler} needs energy-parameterised denoisers (train with --parameterisation "
                                  f"energy); this one has parameterisation '{kind}'")


def energy_and_eps(ctx: StepContext, x: torch.Tensor, t: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(E_t(x) per sample, ε = sqrt(1-ᾱ_t) ∇E_t(x)) of the denoiser; counts one evaluation."""
    ctx.evals += 1
    with torch.inference_mode(False), torch.enable_grad():
        xg = x.detach().clone().requires_grad_(True)
        e = ctx.denoiser.energy(xg, ctx.t_batch(t), ctx.obs)
        (g,) = torch.autograd.grad(e.sum(), xg)
    return e.detach().double(), g.detach() / inv_sigma(ctx.schedule, t)


def _eta(denoiser, t: int, o: MalaOptions | HmcOptions, factor: float) -> float:
    """η_t = step_scale·β_t, capped at cap_scale / curvature bound, times the adapted step ``factor`` (<= 1)."""
    eta = min(o.step_scale * float(denoiser.schedule.betas[t]), o.cap_scale / curvature_bound(denoiser, t))
    return eta * factor


def adapt_step(factor: float, acceptance: float) -> float:
    """The next level's step factor: ×exp(2 (acceptance − TARGET_ACCEPTANCE)), at most 1 (the capped step)."""
    return min(1.0, factor * math.exp(2.0 * (acceptance - TARGET_ACCEPTANCE)))


def _sq(v: torch.Tensor) -> torch.Tensor:
    return v.double().flatten(1).square().sum(1)


def _where(mask: torch.Tensor, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    return torch.where(mask.reshape(-1, *([1] * (a.ndim - 1))), a, b)


def _accept(log_ratio: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    u = torch.rand(log_ratio.shape, generator=generator, dtype=torch.float64)
    return torch.log(u).to(log_ratio.device) < log_ratio


def mala_level(ctx, x, t, o: MalaOptions, factor, noise, generator) -> tuple[torch.Tensor, torch.Tensor, float]:
    """``mcmc_steps`` MALA steps at level t with the step times ``factor``; returns (x, ε at x, acceptance rate)."""
    eta, s = _eta(ctx.denoiser, t, o, factor), inv_sigma(ctx.schedule, t)
    e, eps = energy_and_eps(ctx, x, t)
    accepted = 0.0
    for _ in range(o.mcmc_steps):
        xp = x - (eta * s) * eps + math.sqrt(2 * eta) * noise(x.shape)
        ep, epsp = energy_and_eps(ctx, xp, t)
        fwd, bwd = _sq(xp - x + (eta * s) * eps), _sq(x - xp + (eta * s) * epsp)
        ok = _accept(e - ep + (fwd - bwd) / (4 * eta), generator)
        x, eps, e = _where(ok, xp, x), _where(ok, epsp, eps), torch.where(ok, ep, e)
        accepted += float(ok.double().mean())
    return x, eps, accepted / max(o.mcmc_steps, 1)


def hmc_level(ctx, x, t, o: HmcOptions, factor, noise, generator) -> tuple[torch.Tensor, torch.Tensor, float]:
    """``mcmc_steps`` Metropolis-adjusted, partially refreshed leapfrog runs at level t, the step times ``factor``;
    returns (x, ε at x, acceptance)."""
    h, s, g = math.sqrt(2 * _eta(ctx.denoiser, t, o, factor)), inv_sigma(ctx.schedule, t), o.damping
    e, eps = energy_and_eps(ctx, x, t)
    v, accepted = noise(x.shape), 0.0
    for _ in range(o.mcmc_steps):
        v = g * v + math.sqrt(1 - g * g) * noise(x.shape)
        xp, vp, epsp = x, v, eps
        for _ in range(o.leapfrog):
            vp = vp - (0.5 * h * s) * epsp
            xp = xp + h * vp
            ep, epsp = energy_and_eps(ctx, xp, t)
            vp = vp - (0.5 * h * s) * epsp
        ok = _accept(e + 0.5 * _sq(v) - ep - 0.5 * _sq(vp), generator)
        x, eps, e, v = _where(ok, xp, x), _where(ok, epsp, eps), torch.where(ok, ep, e), _where(ok, vp, -v)
        accepted += float(ok.double().mean())
    return x, eps, accepted / max(o.mcmc_steps, 1)


def _run(name, level_fn, options_cls, denoiser, x_T, obs, generator, steps, stats, progress, precision,
         options) -> torch.Tensor:
    require_energy(denoiser, name)
    o = options_cls.of(options).resolve(denoiser.schedule.T)
    ctx, noise = start(denoiser, x_T, obs, generator, name, precision)
    by_level, factors, factor = {}, {}, 1.0

    def move(x: torch.Tensor, level: Level) -> tuple[torch.Tensor, torch.Tensor]:
        nonlocal factor
        factors[level.t] = factor
        x, eps, by_level[level.t] = level_fn(ctx, x, level.t, o, factor, noise, generator)
        factor = adapt_step(factor, by_level[level.t])
        return x, eps

    x = annealed(ctx, x_T, steps, noise, move, o.mcmc_levels(), name, progress)
    if stats is not None:
        rates = list(by_level.values())
        stats.update(evals_per_sample=ctx.evals, acceptance=sum(rates) / len(rates) if rates else None,
                     acceptance_by_level={str(k): v for k, v in by_level.items()},
                     step_factor_by_level={str(k): v for k, v in factors.items()})
    return x


def mala(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
         stats: dict | None = None, progress: bool = False, precision: str = "fp32", **options) -> torch.Tensor:
    """Annealed MALA (see the module docstring); ``options``: :class:`~motioncomp.sampling.options.MalaOptions`."""
    return _run("mala", mala_level, MalaOptions, denoiser, x_T, obs, generator, steps, stats, progress, precision,
                options)


def hmc(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
        stats: dict | None = None, progress: bool = False, precision: str = "fp32", **options) -> torch.Tensor:
    """Annealed Metropolis-adjusted HMC (see the module docstring); ``options``:
    :class:`~motioncomp.sampling.options.HmcOptions`."""
    return _run("hmc", hmc_level, HmcOptions, denoiser, x_T, obs, generator, steps, stats, progress, precision,
                options)
