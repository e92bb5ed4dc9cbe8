"""Denoisers with an exact ε at every noise level, and the closed forms they are checked against.

Under the VP forward process x_t = sqrt(ᾱ_t) x0 + sqrt(1-ᾱ_t) ε, a Gaussian N(μ, Σ) diffuses to
N(sqrt(ᾱ_t) μ, ᾱ_t Σ + (1-ᾱ_t) I), whose score is -(Σ_t)^{-1}(x - sqrt(ᾱ_t) μ). A mixture's score
is the responsibility-weighted sum of its components' scores. ε = -sqrt(1-ᾱ_t) · score.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from motioncomp.diffusion.schedule import Schedule, ScheduleConfig
from motioncomp.runtime.errors import MotioncompError


def _cov(c, d: int) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    if c.ndim == 0:
        return float(c) * np.eye(d)
    if c.ndim == 1:
        return np.diag(c)
    return c


class GaussianMixtureDenoiser:
    """Exact ε of a Gaussian mixture Σ_k π_k N(μ_k, Σ_k) in ``d`` dimensions (unconditional: ``obs`` is ignored).

    ``covs`` entries may be scalars (isotropic), vectors (diagonal) or full (d, d) matrices.
    """

    def __init__(self, means: Sequence, covs: Sequence, mix: Sequence[float] | None = None,
                 schedule: Schedule | None = None):
        self.means = np.atleast_2d(np.asarray(means, dtype=np.float64))
        k, d = self.means.shape
        if len(covs) != k:
            raise MotioncompError(f"got {len(covs)} covariances for {k} mixture components")
        self.covs = np.stack([_cov(c, d) for c in covs])
        if self.covs.shape != (k, d, d) or np.any(np.linalg.eigvalsh(self.covs) <= 0):
            raise MotioncompError("mixture covariances must be symmetric positive definite (d, d) matrices")
        mix = np.full(k, 1.0 / k) if mix is None else np.asarray(mix, dtype=np.float64)
        if mix.shape != (k,) or np.any(mix <= 0):
            raise MotioncompError(f"mixture weights must be {k} positive numbers, got {mix}")
        self.mix = mix / mix.sum()
        self.schedule = schedule or Schedule(ScheduleConfig())
        self.event_shape = (d,)
        self.clip_range = None
        self.signature = {"dof": d, "schedule": self.schedule.config.to_dict(), "representation": "identity"}
        self._mu = torch.from_numpy(self.means)
        self._cov = torch.from_numpy(self.covs)
        self._logmix = torch.from_numpy(np.log(self.mix))
        diag = np.einsum("kii->ki", self.covs)
        self._diag = torch.from_numpy(diag) if np.allclose(self.covs, diag[:, :, None] * np.eye(d)) else None

    @classmethod
    def gaussian(cls, mean: Sequence[float], cov, schedule: Schedule | None = None) -> "GaussianMixtureDenoiser":
        """A single Gaussian N(mean, cov)."""
        return cls([mean], [cov], None, schedule)

    def score(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """∇ log p_t(x) for x (B, d), t (B,) — computed in float64, returned in x's dtype."""
        xd = x.to(torch.float64)
        a = self.schedule.alphas_cumprod.to(xd.device)[t.to(xd.device).long()]  # (B,)
        diff = xd[:, None, :] - a.sqrt()[:, None, None] * self._mu.to(xd.device)  # (B,K,d)
        if self._diag is not None:  # diagonal covariances: no factorisation needed
            var_t = a[:, None, None] * self._diag.to(xd.device) + (1 - a)[:, None, None]  # (B,K,d)
            sol = diff / var_t
            logdet = torch.log(var_t).sum(-1)
        else:
            eye = torch.eye(xd.shape[-1], dtype=torch.float64, device=xd.device)
            au, inv = torch.unique(a, return_inverse=True)  # factorise once per distinct level, not per row
            cov_t = au[:, None, None, None] * self._cov.to(xd.device) + (1 - au)[:, None, None, None] * eye
            chol = torch.linalg.cholesky(cov_t)[inv]
            sol = torch.cholesky_solve(diff[..., None], chol)[..., 0]  # Σ_t^{-1} diff
            logdet = 2 * torch.log(torch.diagonal(chol, dim1=-2, dim2=-1)).sum(-1)
        logp = self._logmix.to(xd.device) - 0.5 * ((diff * sol).sum(-1) + logdet)  # (B,K), constants cancel
        resp = torch.softmax(logp, dim=-1)
        return (-(resp[..., None] * sol).sum(1)).to(x.dtype)

    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None = None) -> torch.Tensor:
        """ε = -sqrt(1-ᾱ_t) · score."""
        return self.schedule.score_to_eps(self.score(x, t), t)

    def mean_cov(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean and covariance of the mixture."""
        mean = (self.mix[:, None] * self.means).sum(0)
        dm = self.means - mean
        cov = (self.mix[:, None, None] * (self.covs + dm[:, :, None] * dm[:, None, :])).sum(0)
        return mean, cov


def gaussian_product(means: Sequence, covs: Sequence, weights: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Mean and covariance of prod_i N(μ_i, Σ_i)^{w_i} (normalised); the total precision must be positive definite."""
    means = np.atleast_2d(np.asarray(means, dtype=np.float64))
    d = means.shape[1]
    prec = sum(w * np.linalg.inv(_cov(c, d)) for c, w in zip(covs, weights))
    if np.any(np.linalg.eigvalsh(prec) <= 0):
        raise MotioncompError(f"the weighted product with weights {list(weights)} is not normalisable")
    cov = np.linalg.inv(prec)
    mean = cov @ sum(w * np.linalg.inv(_cov(c, d)) @ m for m, c, w in zip(means, covs, weights))
    return mean, cov
