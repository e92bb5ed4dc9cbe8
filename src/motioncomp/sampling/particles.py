"""Weighted particle systems for sequential Monte Carlo: groups of particles, effective sample size, systematic
resampling.

Particles are grouped by their conditioning: rows of ``obs`` that are equal form one group, and
resampling never mixes groups, so every particle (and every output drawn from a group) keeps
its own initial state. Without ``obs`` all particles form one group. Uniform draws come from
the sampler's CPU generator, so a seed fixes the result.
"""

from __future__ import annotations

import torch


def particle_groups(obs: torch.Tensor | None, n: int) -> list[torch.Tensor]:
    """Index tensors (CPU, long) of the groups of equal ``obs`` rows, in order of first appearance; one group without obs."""
    if obs is None:
        return [torch.arange(n)]
    _, inverse = torch.unique(obs.detach().cpu().reshape(n, -1), dim=0, return_inverse=True)
    first: dict[int, int] = {}
    for i, g in enumerate(inverse.tolist()):
        first.setdefault(g, i)
    return [(inverse == g).nonzero()[:, 0] for g in sorted(first, key=first.get)]


def normalised(logw: torch.Tensor) -> torch.Tensor:
    """Weights exp(logw) normalised to sum 1 (float64)."""
    return torch.softmax(logw.double(), dim=0)


def ess_fraction(logw: torch.Tensor) -> float:
    """Effective sample size (Σw)² / Σw² as a fraction of the number of particles (1 for equal weights)."""
    w = normalised(logw)
    return float(1.0 / (w.square().sum() * len(w)))


def systematic_resample(logw: torch.Tensor, m: int, generator: torch.Generator) -> torch.Tensor:
    """``m`` indices into ``logw`` drawn by systematic resampling (one uniform from ``generator``)."""
    w = normalised(logw.cpu())
    u = (torch.rand((), generator=generator, dtype=torch.float64) + torch.arange(m, dtype=torch.float64)) / m
    cdf = torch.cumsum(w, 0)
    cdf[-1] = 1.0  # guard against round-off below the last uniform
    return torch.searchsorted(cdf, u).clamp_(max=len(w) - 1)


class ParticleWeights:
    """Log-weights of grouped particles; resamples a group when its ESS fraction falls below ``threshold``."""

    def __init__(self, groups: list[torch.Tensor], n: int, threshold: float):
        self.groups, self.threshold = groups, threshold
        self.logw = torch.zeros(n, dtype=torch.float64)
        self.ess_trace: list[float] = []
        self.resamplings = 0
        self.resampled_levels = 0

    def add(self, increment: torch.Tensor) -> None:
        """Add a per-particle log-weight increment."""
        self.logw += increment.detach().double().cpu()

    def finite(self) -> bool:
        """Whether every log-weight is finite."""
        return bool(torch.isfinite(self.logw).all())

    def min_ess(self) -> float:
        """The smallest ESS fraction over the groups."""
        return min(ess_fraction(self.logw[g]) for g in self.groups)

    def maybe_resample(self, generator: torch.Generator) -> torch.Tensor | None:
        """Record the smallest ESS fraction; resample the groups below the threshold. Returns the ancestor index
        of every particle (identity outside resampled groups), or None when no group was resampled."""
        ess = [ess_fraction(self.logw[g]) for g in self.groups]
        self.ess_trace.append(min(ess))
        low = [i for i, e in enumerate(ess) if e < self.threshold]
        if not low:
            return None
        ancestors = torch.arange(len(self.logw))
        for i in low:
            g = self.groups[i]
            ancestors[g] = g[systematic_resample(self.logw[g], len(g), generator)]
            self.logw[g] = 0.0
        self.resamplings += len(low)
        self.resampled_levels += 1
        return ancestors

    def final_draw(self, rows: list[torch.Tensor], generator: torch.Generator) -> torch.Tensor:
        """For each group, len(rows[i]) particle indices drawn by its final weights (systematic resampling)."""
        out = []
        for g, r in zip(self.groups, rows):
            out.append(g[systematic_resample(self.logw[g], len(r), generator)])
        return torch.cat(out) if out else torch.zeros(0, dtype=torch.long)
