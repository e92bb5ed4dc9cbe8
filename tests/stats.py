"""Tolerances for tests on Monte Carlo estimates: K standard errors of the estimator at the n a test uses.

The rule is written here once (docs/testing.md lists every assertion that uses it). A tolerance of
K = 4 standard errors fails a correct sampler with probability about 6e-5 per compared number, so
a run on another CPU, whose floating point draws another sample, passes as this one does. Sample
sizes are the number of independent draws, or an effective sample size where draws are correlated
(SMC particles that share ancestors: :func:`smc_n_eff`).
"""

from __future__ import annotations

import math

K = 4.0  # standard errors; the project's minimum margin for an assertion on a Monte Carlo estimate

# Biases that samplers keep, allowed on top of the K standard errors (measured: docs/testing.md, BENCHMARKS.md).
DDPM_VAR_BIAS = 0.10  # ddpm / ddim on 100 levels leave a Gaussian's variance 4-8% low (the β̃ posterior variance)
ULA_PRODUCT_BIAS = (0.01, 0.03)  # ULA on the 2-D product: mean 0.8%, variance 2% (within the benchmark's 1% / 3%)


def mean_tolerance(sd, n: float, k: float = K):
    """k standard errors of a sample mean of ``n`` draws with standard deviation ``sd`` (scalar or array)."""
    return k * sd / math.sqrt(n)


def norm_tolerance(cov_trace: float, n: float, k: float = K) -> float:
    """k times the root-mean-square of ‖m̂ − m‖ for the mean vector of ``n`` draws: k·sqrt(tr Σ / n)."""
    return k * math.sqrt(cov_trace / n)


def var_tolerance(n: float, k: float = K) -> float:
    """k standard errors of s²/σ² − 1, the relative error of a sample variance of ``n`` Gaussian draws:
    k·sqrt(2/(n − 1))."""
    return k * math.sqrt(2.0 / (n - 1))


def proportion_tolerance(p, n: float, k: float = K):
    """k standard errors of a frequency of ``n`` Bernoulli(p) draws: k·sqrt(p(1 − p)/n) (scalar or array)."""
    return k * (p * (1 - p) / n) ** 0.5


def smc_n_eff(n: int, final_ess: float) -> float:
    """Effective sample size of ``n`` SMC outputs drawn from ``n`` weighted particles whose final weights have ESS
    fraction ``final_ess`` (the sampler's ``stats["final_ess"]``): 1/n_eff = 1/(f·n) + 1/n, Kong's ESS of the
    weights plus the noise of the final resampling. Shared ancestry from earlier resamplings is not in it; on the
    analytic products the measured spread over seeds is smaller than this bound gives (docs/testing.md)."""
    return n * final_ess / (1.0 + final_ess)


def ula_product_tolerances(n: float, k: float = K) -> tuple[float, float]:
    """Bounds on each dimension's relative mean and variance error of ``n`` independent ULA draws of the 2-D product
    N((3, 3), 0.8 I): ULA's known bias plus k standard errors (sqrt(0.8/n)/3 and sqrt(2/(n − 1)))."""
    return (ULA_PRODUCT_BIAS[0] + mean_tolerance(0.8**0.5, n, k) / 3.0,
            ULA_PRODUCT_BIAS[1] + var_tolerance(n, k))
