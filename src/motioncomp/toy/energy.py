"""Energy-parameterised toy experts: Gaussian mixtures with an exact energy E_t = -log p_t (+ a constant per level).

The diffused mixture Σ_k π_k N(sqrt(ᾱ_t) μ_k, Σ_{k,t}) has E_t(x) = -logsumexp_k(log π_k - ½ d_kᵀ Σ_{k,t}⁻¹ d_k
- ½ log det Σ_{k,t}), d_k = x - sqrt(ᾱ_t) μ_k, and score -∇E_t, the same ε as
:class:`~motioncomp.toy.analytic.GaussianMixtureDenoiser`. The Metropolis-adjusted samplers
(:mod:`motioncomp.sampling.metropolis`) need it.
"""

from __future__ import annotations

import torch

from motioncomp.toy.analytic import GaussianMixtureDenoiser


class GaussianMixtureEnergy(GaussianMixtureDenoiser):
    """A :class:`GaussianMixtureDenoiser` that also gives its energy (differentiable in x)."""

    parameterisation = "energy"

    def energy(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None = None) -> torch.Tensor:
        """E_t(x) = -log p_t(x) up to a constant per level, per row of x (B, d); float64."""
        xd = x.to(torch.float64)
        a = self.schedule.alphas_cumprod.to(xd.device)[t.to(xd.device).long()]
        eye = torch.eye(xd.shape[-1], dtype=torch.float64, device=xd.device)
        cov_t = a[:, None, None, None] * self._cov.to(xd.device) + (1 - a)[:, None, None, None] * eye
        chol = torch.linalg.cholesky(cov_t)  # (B, K, d, d)
        diff = xd[:, None, :] - a.sqrt()[:, None, None] * self._mu.to(xd.device)
        z = torch.linalg.solve_triangular(chol, diff[..., None], upper=False)[..., 0]
        logdet = 2 * torch.log(torch.diagonal(chol, dim1=-2, dim2=-1)).sum(-1)
        return -torch.logsumexp(self._logmix.to(xd.device) - 0.5 * (z.square().sum(-1) + logdet), dim=-1)
