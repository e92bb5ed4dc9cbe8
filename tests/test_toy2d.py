"""The 2-D toy: closed-form acceptance checks at small n, the learned MLP experts, and the written outputs."""

import json

import numpy as np
import pytest
import torch
from stats import DDPM_VAR_BIAS, mean_tolerance, ula_product_tolerances, var_tolerance

from motioncomp.runtime.errors import MotioncompError
from motioncomp.toy.analytic import gaussian_product
from motioncomp.toy.toy2d import check_against_exact, relative_errors, toy2d, weight_key


def test_gaussian_product_closed_form():
    mean, cov = gaussian_product([[5, 5], [-5, -5]], [1.0, 1.0], [2 / 3, 1 / 3])
    assert np.allclose(mean, 5 / 3) and np.allclose(cov, np.eye(2))
    mean, cov = gaussian_product([[1, 0], [0, 2]], [[[2, 0], [0, 1]], 0.5], [1, -0.2])
    prec = np.diag([0.5, 1.0]) - 0.2 * 2 * np.eye(2)
    assert np.allclose(cov, np.linalg.inv(prec))
    assert np.allclose(mean, cov @ (np.diag([0.5, 1.0]) @ [1, 0] - 0.4 * np.array([0, 2])))
    with pytest.raises(MotioncompError, match="not normalisable"):
        gaussian_product([[0, 0], [1, 1]], [1.0, 1.0], [1, -2])


@pytest.mark.parametrize("sampler", ["ddpm", "ula"])
def test_analytic_blend_matches_closed_form(sampler, tmp_path):
    n = 1500
    result = toy2d(sampler=sampler, analytic=True, n=n, out_dir=tmp_path, seed=0, progress=False)
    var_rel = var_tolerance(n) + (DDPM_VAR_BIAS if sampler == "ddpm" else 0.0)  # 4 SE (+ ddpm's known bias)
    assert check_against_exact(result, mean_se=4.0, var_rel=var_rel) == []  # means: 4 SE
    exact = np.array([r["exact_mean"] for r in result["weightings"]])
    assert np.allclose(exact, [[0, 0], [5 / 3, 5 / 3], [-5 / 3, -5 / 3]])
    for e, m in zip(result["experts"], ([5, 5], [-5, -5])):
        assert np.allclose(e["mean"], m, rtol=0, atol=mean_tolerance(1.0, n))  # 4 SE (unit variance)
    saved = json.loads((tmp_path / "stats.json").read_text())
    assert saved["weightings"][1]["mean"] == pytest.approx(result["weightings"][1]["mean"])
    with np.load(tmp_path / "samples.npz") as z:
        assert z[weight_key((2, 1))].shape == (1500, 2)
    assert (tmp_path / "toy2d.png").stat().st_size > 10_000


def test_product_mode_unequal_variances_ula_exact_ddpm_not():
    n = 3000  # at 1500 ddpm's ~32% variance error would sit only 3.9 of its SE outside ULA's band
    kw = dict(weights=[(1, 1)], analytic=True, n=n, mode="product", stds=(1.0, 2.0), seed=1, progress=False)
    ula = relative_errors(toy2d(sampler="ula", **kw)["weightings"][0])
    ddpm = relative_errors(toy2d(sampler="ddpm", **kw)["weightings"][0])
    # the target N((3, 3), 0.8 I): ULA's known bias plus 4 SE of noise
    mean_tol, var_tol = ula_product_tolerances(n)
    assert ula["mean_rel"] < mean_tol and ula["var_rel"] < var_tol, ula
    assert ddpm["mean_rel"] > mean_tol and ddpm["var_rel"] > var_tol, ddpm  # ~28% / ~32% off: outside by > 7 SE


@pytest.mark.slow
def test_learned_experts_reach_the_analytic_means():
    result = toy2d(sampler="ddpm", analytic=False, n=1000, seed=0, progress=False)
    # Sampling noise at n = 1000: SE(mean) = 0.032, SE(s²)/σ² = 0.045. The bounds are 16, 9 and 5.6 SE; the learned
    # ε's own bias takes the rest (measured: means <= 0.05 off, expert variances 0.93-0.98).
    for row in result["weightings"]:
        assert np.abs(np.array(row["mean"]) - row["exact_mean"]).max() < 0.5, row
    for e in result["experts"]:
        assert np.abs(np.array(e["mean"]) - e["mean_true"]).max() < 0.3
        assert np.allclose(np.diag(e["cov"]), 1.0, rtol=0.25)


@pytest.mark.slow
def test_learned_experts_under_ula_reach_the_analytic_blend():
    # ULA equilibrates to the composed density far from both experts' data (the origin for 1:1):
    # a learned ε that extrapolates badly there shifts the means (measured up to 0.87) and
    # shrinks the variances (0.22 instead of 1) although DDPM with the same experts looks fine.
    result = toy2d(sampler="ula", analytic=False, n=600, seed=0, progress=False)
    rows = result["weightings"]
    # n = 600: the bounds are 12 SE (mean, SE 0.041) and 5.2 SE (variance ratio, SE 0.058); the learned ε's bias
    # measured at n = 1200: means <= 0.08 off, variance ratios 0.92-1.06
    mean_err = [np.abs(np.array(r["mean"]) - r["exact_mean"]).max() for r in rows]
    assert max(mean_err) < 0.5, mean_err
    var = [np.diag(r["cov"]) / np.diag(r["exact_cov"]) for r in rows]
    assert np.allclose(var, 1.0, atol=0.3), var


@pytest.mark.slow
def test_learned_eps_extrapolates_the_gaussian_score():
    from motioncomp.toy.analytic import GaussianMixtureDenoiser
    from motioncomp.toy.mlp import train_toy_denoiser

    learned = train_toy_denoiser((5.0, 5.0), seed=0)
    exact = GaussianMixtureDenoiser.gaussian((5.0, 5.0), 1.0)
    x = torch.tensor([[0.0, 0.0], [-5.0, -5.0], [5.0, -5.0]]).repeat(3, 1)
    t = torch.tensor([0, 10, 49]).repeat_interleave(3)
    # far from the data the score is -ε/sqrt(1-ᾱ_t): compare in score units, where 0.3 is a small shift (the old MLP: 30)
    sigma = (1 - learned.schedule.alphas_cumprod[t].float()).sqrt()[:, None]
    err = (learned.eps(x, t) - exact.eps(x, t)) / sigma
    assert err.abs().max() < 0.3, err


def test_seeded_runs_are_identical_and_bad_weights_fail():
    a = toy2d(weights=[(1, 2)], analytic=True, n=200, seed=5)
    b = toy2d(weights=[(1, 2)], analytic=True, n=200, seed=5)
    assert a["weightings"][0]["mean"] == b["weightings"][0]["mean"]
    with pytest.raises(MotioncompError, match="pairs"):
        toy2d(weights=[(1, 2, 3)], analytic=True, n=10)
    with pytest.raises(MotioncompError, match="positive sum"):
        toy2d(weights=[(1, -1)], analytic=True, n=10)


def test_uhmc_on_the_toy_reaches_the_blend_means():
    n = 600  # independent chains, so the sample's own SE is the estimator's (smc's correlated outputs are not tested here)
    result = toy2d(weights=[(1, 1)], sampler="uhmc", analytic=True, n=n, seed=0, progress=False)
    # means only (4 SE); the variances of these samplers are measured in BENCHMARKS.md
    assert check_against_exact(result, mean_se=4.0, var_rel=float("inf")) == []


def test_the_toy_offers_the_samplers_its_experts_support():
    from motioncomp.sampling.composition import Composition
    from motioncomp.sampling.registry import SAMPLERS, supported_samplers
    from motioncomp.toy.toy2d import toy_experts

    comp = Composition(toy_experts(analytic=True), [1.0, 1.0])
    assert supported_samplers(comp) == tuple(s for s in SAMPLERS if s not in ("mala", "hmc"))  # no energies
    with pytest.raises(MotioncompError, match="toy2d cannot sample with 'mala': its experts have no energy"):
        toy2d(weights=[(1, 1)], sampler="mala", analytic=True, n=10)
