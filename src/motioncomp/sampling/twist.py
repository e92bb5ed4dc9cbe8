"""The twisted (Feynman-Kac) correction of SMC for compositions with guides (constraint experts).

A guide is not a diffused density, so it stays out of the products' weight rate; instead the annealed
target is π_t(x) ∝ p_t(x)·G_t(x), G_t = exp(Σ_j λ_j log G_j(x, t)) the guides' potentials (the composition's
``log_potential``), and the guided DDPM step is a proposal q̃ whose mean is the prior's shifted by the
guides' ε. The step t -> prev then multiplies the weight by (Wu et al. 2023, twisted diffusion sampler)

    p(x_prev | x_t) G_prev(x_prev) / (q̃(x_prev | x_t) G_t(x_t)),

both transitions Gaussian with the DDPM step's std, their means from the prior's and the composed ε. At the
last step (std 0) only the potentials' ratio is kept, and G_{-1} is exp(−λ C) of the clean sample itself.

The MCMC moves leave the prior's π_t invariant, not the twisted one, so on the levels where a guide acts
(below :func:`guided_from`) they would undo what the weights select; smc takes no moves there.
"""

from __future__ import annotations

import torch

from motioncomp.sampling.steps import NoiseSource, StepContext, ddpm_coefficients


def guide_count(denoiser) -> int:
    """How many guides (constraint experts) the composition has; they are the last terms of ``expert_eps``."""
    return len(getattr(denoiser, "guides", ()) or ())


def guided_from(denoiser) -> float:
    """The level below which some guide acts (its ``t_max``; -inf without guides)."""
    return max((float(getattr(d, "t_max", float("inf"))) for d, _ in getattr(denoiser, "guides", ()) or ()),
               default=float("-inf"))


def log_potential(ctx: StepContext, x: torch.Tensor, t: int, prior_eps: torch.Tensor | None) -> torch.Tensor:
    """Σ_j λ_j log G_j at (x, t) per particle (float64; t < 0: x is the clean sample)."""
    t_b = ctx.t_batch(t) if t >= 0 else torch.full((x.shape[0],), -1, dtype=torch.long, device=x.device)
    out = ctx.denoiser.log_potential(x, t_b, ctx.obs, prior_eps)
    return torch.zeros(x.shape[0], dtype=torch.float64, device=x.device) if out is None else out.double()


def twisted_step(ctx, x: torch.Tensor, t: int, prev: int, noise: NoiseSource, terms: list,
                 n_guides: int) -> tuple[torch.Tensor, torch.Tensor]:
    """The guided DDPM step t -> prev and the log-weight increment of its twist (see the module docstring).

    ``terms``: the experts' (w, ε) at (x, t), the guides last; ``ctx``: an ``smc.ExpertContext``.
    """
    prior = sum(w * e for w, e in terms[: len(terms) - n_guides])
    eps_c = prior + sum(w * e for w, e in terms[len(terms) - n_guides:])
    c_x0, c_xt, std = ddpm_coefficients(ctx.schedule, t, prev)
    final = prev < 0
    mean_g = c_x0 * ctx.x0(x, eps_c, t, final=final) + c_xt * x
    inc = -log_potential(ctx, x, t, prior)
    if std > 0:
        mean_p = c_x0 * ctx.x0(x, prior, t) + c_xt * x
        x_prev = mean_g + std * noise(x.shape)
        sq = lambda d: d.double().flatten(1).square().sum(1)  # noqa: E731
        inc = inc + (sq(x_prev - mean_g) - sq(x_prev - mean_p)) / (2.0 * std * std)
    else:
        x_prev = mean_g
    prior_prev = None if final else sum(w * e for w, e in ctx.terms_at(x_prev, prev)[: len(terms) - n_guides])
    return x_prev, inc + log_potential(ctx, x_prev, prev, prior_prev)
