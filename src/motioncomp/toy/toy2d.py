"""The 2-D toy of the paper's Fig. 2: composing two Gaussians' diffusion models by weighted sums of scores.

Experts: N((5,5), s1² I) and N((-5,-5), s2² I), either analytic (exact ε at every level,
:class:`~motioncomp.toy.analytic.GaussianMixtureDenoiser`) or learned small MLPs
(:func:`~motioncomp.toy.mlp.train_toy_denoiser`). For each weighting (w1, w2) the
composition targets p1^w1 p2^w2 (normalised weights in ``blend`` mode), a Gaussian whose mean and
covariance :func:`~motioncomp.toy.analytic.gaussian_product` gives in closed form. With
equal variances and blend weights that is N(w1 μ1 + w2 μ2, s² I).

Outputs in ``out_dir``: ``toy2d.png`` (the two experts, then each weighting), ``samples.npz``
(``expert_1``, ``expert_2``, ``w_<w1>_<w2>`` arrays of shape (n, 2)) and ``stats.json``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal, Sequence

import numpy as np
import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_save_npz, atomic_write_bytes, atomic_write_json
from motioncomp.sampling.composition import Composition
from motioncomp.sampling.registry import SAMPLERS, supported_samplers
from motioncomp.sampling.samplers import sample
from motioncomp.toy.analytic import GaussianMixtureDenoiser, gaussian_product
from motioncomp.toy.figure import render_figure, weight_key

MEANS = ((5.0, 5.0), (-5.0, -5.0))
DEFAULT_WEIGHTS = ((1.0, 1.0), (2.0, 1.0), (1.0, 2.0))


def toy_experts(analytic: bool, stds: Sequence[float] = (1.0, 1.0), seed: int = 0, progress: bool = False) -> list:
    """The two expert denoisers: exact Gaussians, or MLPs trained on their samples (seeds seed, seed+1)."""
    if analytic:
        return [GaussianMixtureDenoiser.gaussian(m, s**2) for m, s in zip(MEANS, stds)]
    from motioncomp.toy.mlp import train_toy_denoiser

    return [train_toy_denoiser(m, s, seed=seed + i, progress=progress) for i, (m, s) in enumerate(zip(MEANS, stds))]


def sample_stats(x: np.ndarray) -> dict:
    """Mean, covariance, per-dimension standard errors of the mean and the sample count."""
    x = np.asarray(x, dtype=np.float64)
    cov = np.cov(x, rowvar=False)
    return {"mean": x.mean(0).tolist(), "cov": cov.tolist(), "mean_se": np.sqrt(np.diag(cov) / len(x)).tolist(),
            "n": int(len(x))}


def toy2d(weights: Sequence[Sequence[float]] = DEFAULT_WEIGHTS, sampler: str = "ddpm",
          analytic: bool = False, n: int = 1000, out_dir: Path | None = None, seed: int = 0,
          mode: Literal["blend", "product"] = "blend", stds: Sequence[float] = (1.0, 1.0),
          progress: bool = False, **sampler_options) -> dict:
    """Sample each expert and each weighting; return (and write to ``out_dir``) the statistics.

    The result maps ``experts`` to the two experts' sample stats and ``weightings`` to one entry per
    weighting: the weights, the sample stats and the exact product (``exact_mean``, ``exact_cov``).
    ``sampler``: any registered sampler the toy's composition supports (a one-line error for the others).
    """
    weights = [tuple(float(v) for v in w) for w in weights]
    if not weights or any(len(w) != 2 for w in weights):
        raise MotioncompError(f"toy2d weightings must be pairs like (1, 1), got {weights}")
    if len(stds) != 2 or not all(s > 0 for s in stds):
        raise MotioncompError(f"toy2d stds must be two positive numbers, got {stds}")
    gen = torch.Generator().manual_seed(seed)
    experts = toy_experts(analytic, stds, seed, progress)
    if sampler not in (ok := supported_samplers(Composition(experts, weights[0], mode))):
        raise MotioncompError(f"toy2d cannot sample with '{sampler}': its experts have no energy (valid: "
                              f"{', '.join(ok)})" if sampler in SAMPLERS else f"unknown sampler '{sampler}' "
                              f"(valid: {', '.join(ok)})")
    samples: dict[str, np.ndarray] = {}
    for i, e in enumerate(experts):
        samples[f"expert_{i + 1}"] = sample(e, n, obs=None, sampler="ddpm", generator=gen, progress=progress).numpy()
    rows = []
    for w in weights:
        comp = Composition(experts, w, mode)
        x = sample(comp, n, obs=None, sampler=sampler, generator=gen, progress=progress, **sampler_options).numpy()
        samples[weight_key(w)] = x
        mean, cov = gaussian_product(MEANS, [s**2 for s in stds], comp.weights)
        rows.append({"weights": list(w), "normalised_weights": comp.weights, **sample_stats(x),
                     "exact_mean": mean.tolist(), "exact_cov": cov.tolist()})
    result = {
        "sampler": sampler, "analytic": analytic, "mode": mode, "n": n, "seed": seed, "stds": list(stds),
        "sampler_options": sampler_options,
        "experts": [{"mean_true": list(m), "std_true": s, **sample_stats(samples[f"expert_{i + 1}"])}
                    for i, (m, s) in enumerate(zip(MEANS, stds))],
        "weightings": rows,
    }
    if out_dir is not None:
        out_dir = Path(out_dir)
        atomic_save_npz(out_dir / "samples.npz", **samples)
        atomic_write_json(out_dir / "stats.json", result)
        atomic_write_bytes(out_dir / "toy2d.png", render_figure(samples, result))
    return result


def check_against_exact(result: dict, mean_se: float = 4.0, var_rel: float = 0.10) -> list[str]:
    """Failures of the acceptance check (mean within ``mean_se`` standard errors, variance within ``var_rel``)."""
    failures = []
    for row in result["weightings"]:
        m, e = np.asarray(row["mean"]), np.asarray(row["exact_mean"])
        se = np.asarray(row["mean_se"])
        var, evar = np.diag(np.asarray(row["cov"])), np.diag(np.asarray(row["exact_cov"]))
        if np.any(np.abs(m - e) > mean_se * se):
            failures.append(f"w={row['weights']}: mean {m.round(3).tolist()} vs exact {e.round(3).tolist()}")
        if np.any(np.abs(var / evar - 1) > var_rel):
            failures.append(f"w={row['weights']}: variance {var.round(3).tolist()} vs exact {evar.round(3).tolist()}")
    return failures


def relative_errors(row: dict) -> dict:
    """Mean and variance relative errors (averaged over the two dimensions) of one weighting."""
    m, e = np.asarray(row["mean"]), np.asarray(row["exact_mean"])
    var, evar = np.diag(np.asarray(row["cov"])), np.diag(np.asarray(row["exact_cov"]))
    scale = np.where(np.abs(e) > 0, np.abs(e), math.nan)
    return {"mean_rel": float(np.nanmean(np.abs(m - e) / scale)) if np.isfinite(scale).any() else math.nan,
            "mean_abs": float(np.abs(m - e).max()), "var_rel": float(np.mean(np.abs(var / evar - 1)))}
