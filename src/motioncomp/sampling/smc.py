"""Feynman-Kac corrected sequential Monte Carlo for compositions, after Skreta et al., "Feynman-Kac Correctors
in Diffusion" (ICML 2025).

Reverse diffusion with the composed score S = Σ_i w_i s_i does not follow the annealed target
π_t ∝ prod_i q_{i,t}^{w_i}; importance weights along the path correct it. For the VP reverse SDE
dx = (½ β x + β S) dτ + sqrt(β) dW̄, inserting each q_i's Fokker-Planck equation into the
Feynman-Kac formula leaves, up to a constant that self-normalisation removes,

    d log w = (β / 2) (‖S‖² − Σ_i w_i ‖s_i‖²) dτ,

which needs the experts' scores only (for w = (1, 1): β ⟨s_1, s_2⟩; for one expert: 0). On the
DDPM grid the increment of the step t -> prev is (β_{t→prev} / 2) (‖ε_c‖² − Σ_i w_i ‖ε_i‖²) / (1-ᾱ_t),
with β_{t→prev} = 1 − ᾱ_t/ᾱ_prev and every ε at the particle's x_t, the same evaluation the DDPM
move uses. Since prod_i N(0, I)^{w_i} ∝ N(0, I/Σw), particles start at x_T / sqrt(Σ_i w_i).

At each level: the groups whose ESS fell below ``ess_threshold`` are resampled (systematic), the
particles take MCMC moves at π_t (``moves``: ULA or U-HMC, at the levels ``levels``, after a
resampling or at every such level, ``move_every``), the weights take the step's increment and the
particles the DDPM move. At the end each group is resampled once more to equal weights. Groups:
:mod:`motioncomp.sampling.particles` (equal obs rows; ``particles`` copies of each row).

Guides (constraint experts) enter as a twist of the weights instead, and no moves are taken on the levels
where they act: :mod:`motioncomp.sampling.twist`.

Defaults, the derivation and the measurements: docs/samplers.md, BENCHMARKS.md.
"""

from __future__ import annotations

import math

import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.denoiser import denoiser_info
from motioncomp.sampling.levels import Level, run_levels
from motioncomp.sampling.options import SmcOptions
from motioncomp.sampling.particles import ParticleWeights, particle_groups
from motioncomp.sampling.steps import NoiseSource, StepContext, alpha_bar, ddpm_step_from_eps
from motioncomp.sampling.uhmc import leapfrog_size, underdamped_moves
from motioncomp.sampling.twist import guide_count, guided_from, twisted_step
from motioncomp.sampling.ula import langevin_steps, step_size


class ExpertContext(StepContext):
    """A :class:`StepContext` whose ε comes from the experts one by one, keeping the last (x, t, terms) evaluated."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.last: tuple[torch.Tensor, int, list] | None = None

    def eps(self, x: torch.Tensor, t: int) -> torch.Tensor:
        """Σ_i w_i ε_i(x, t), remembering each (w_i, ε_i)."""
        self.evals += 1
        each = getattr(self.denoiser, "expert_eps", None)
        with torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.precision == "bf16"):
            terms = each(x, self.t_batch(t), self.obs) if each else [(1.0, self.denoiser.eps(x, self.t_batch(t), self.obs))]
        terms = [(w, e.float()) for w, e in terms]
        self.last = (x, t, terms)
        return sum(w * e for w, e in terms)

    def terms_at(self, x: torch.Tensor, t: int) -> list:
        """The experts' (w_i, ε_i) at (x, t), reused when that was the last evaluation."""
        if self.last is None or self.last[0] is not x or self.last[1] != t:
            self.eps(x, t)
        return self.last[2]


def _increment(ctx: ExpertContext, x: torch.Tensor, t: int, prev: int,
               guides: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """(composed ε at x_t, the FK log-weight increment of the step t -> prev) per particle; the last ``guides``
    terms (constraint experts) stay out of the rate (their twist: :mod:`motioncomp.sampling.twist`)."""
    terms = ctx.terms_at(x, t)
    terms = terms[: len(terms) - guides]
    eps_c = sum(w * e for w, e in terms)
    beta = 1.0 - alpha_bar(ctx.schedule, t) / alpha_bar(ctx.schedule, prev)
    sq = lambda e: e.double().flatten(1).square().sum(1)  # noqa: E731
    gap = sq(eps_c) - sum(w * sq(e) for w, e in terms)
    return eps_c, (0.5 * beta / (1.0 - alpha_bar(ctx.schedule, t))) * gap


def _move(ctx: StepContext, x: torch.Tensor, t: int, o: SmcOptions, noise: NoiseSource) -> torch.Tensor:
    if o.moves == "ula":
        return langevin_steps(ctx, x, t, o.mcmc_steps, step_size(ctx.denoiser, t, o.step_scale, None, True), noise)
    h = leapfrog_size(ctx.denoiser, t, o.step_scale)
    return underdamped_moves(ctx, x, None, t, o.mcmc_steps, o.leapfrog, h, o.damping, noise)[0]


def _expand(x_T: torch.Tensor, obs, p: int, noise: NoiseSource, mass: float):
    """``p`` particles per row (x_T first, then fresh draws), scaled to N(0, I/Σw); obs repeated to match."""
    x = x_T if p == 1 else torch.cat([x_T, noise((x_T.shape[0] * (p - 1), *x_T.shape[1:]))])
    if mass > 0 and mass != 1.0:
        x = x / math.sqrt(mass)
    return x, (None if obs is None else obs.repeat(p, *([1] * (obs.ndim - 1))))


def smc(denoiser, x_T: torch.Tensor, *, obs=None, generator: torch.Generator, steps: int | None = None,
        stats: dict | None = None, progress: bool = False, precision: str = "fp32", **options) -> torch.Tensor:
    """FK-corrected SMC from x_T (see the module docstring); ``options``: :class:`~motioncomp.sampling.options.SmcOptions`.

    Returns one sample per row of x_T, each drawn from the particles of its own obs group. ``stats``,
    when given, receives ``ess`` (the smallest group ESS fraction at every level, before resampling),
    ``resamplings`` (group resamplings), ``resampled_levels``, ``particles``, ``groups`` and
    ``evals_per_sample`` (ε-evaluations of the composition per output, all particles counted).
    """
    o = SmcOptions.of(options).resolve(denoiser.schedule.T)
    n, p = x_T.shape[0], o.particles
    noise = NoiseSource(generator, x_T.device, x_T.dtype)
    x, obs_p = _expand(x_T, obs, p, noise, denoiser_info(denoiser).weight_sum)
    ctx = ExpertContext(denoiser, obs_p, x.shape[0], x.device, "smc", precision)
    groups = particle_groups(obs_p, x.shape[0])
    pw = ParticleWeights(groups, x.shape[0], o.ess_threshold)
    guides, guided = guide_count(denoiser), guided_from(denoiser)

    def step(x: torch.Tensor, level: Level) -> torch.Tensor:
        ancestors = pw.maybe_resample(generator)
        if ancestors is not None:
            x = x[ancestors.to(x.device)]
        if level.mcmc and level.t >= guided and (ancestors is not None or o.move_every == "level"):
            x = _move(ctx, x, level.t, o, noise)
            ctx.record(level.label(f"{o.moves} moves"), x)
        eps_c, inc = _increment(ctx, x, level.t, level.prev, guides)
        if guides:
            x, twist = twisted_step(ctx, x, level.t, level.prev, noise, ctx.terms_at(x, level.t), guides)
            inc = inc + twist
        pw.add(inc)
        if not pw.finite():
            raise MotioncompError(f"smc particle weights became NaN/inf at step {level.i + 1} (t={level.t}, ESS before it "
                                  f"{pw.ess_trace[-1]:.3g}; check the composition's weights and the denoisers)")
        return x if guides else ddpm_step_from_eps(ctx, x, eps_c, level.t, level.prev, noise)

    x = run_levels(ctx, x, steps, step, o.mcmc_levels(), progress)
    rows = [g[g < n] for g in groups]  # the output rows of each group (its copies of the original obs rows)
    picked = pw.final_draw(rows, generator)
    out = torch.empty_like(x_T)
    out[torch.cat(rows).to(x.device)] = x[picked.to(x.device)]
    if stats is not None:
        stats.update(ess=pw.ess_trace, final_ess=pw.min_ess(), resamplings=pw.resamplings,
                     resampled_levels=pw.resampled_levels, particles=p, groups=len(groups),
                     evals_per_sample=ctx.evals * p)
    return out
