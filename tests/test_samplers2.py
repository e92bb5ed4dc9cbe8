"""Samplers II: U-HMC and FK-corrected SMC on analytic products, particle groups, stats, bad input."""

import math

import numpy as np
import pytest
import torch

from motioncomp.bench.products import PRODUCTS, product_errors, product_target
from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.composition import Composition
from motioncomp.sampling.particles import ess_fraction, particle_groups, systematic_resample
from motioncomp.sampling.registry import SAMPLERS
from motioncomp.sampling.samplers import sample
from motioncomp.sampling.options import SmcOptions, UhmcOptions
from motioncomp.sampling.smc import ExpertContext, _increment
from motioncomp.toy.analytic import GaussianMixtureDenoiser
from stats import mean_tolerance, norm_tolerance, smc_n_eff, var_tolerance


def _run(comp, n, sampler, seed=0, obs=None, **kw):
    stats: dict = {}
    x = sample(comp, n, obs=obs, sampler=sampler, generator=torch.Generator().manual_seed(seed), stats=stats, **kw)
    return x, stats


def _tolerances(mean, cov, n_eff, mean_bias, var_bias):
    """product_errors' bounds: the bias a sampler may keep plus 4 standard errors at n_eff draws."""
    mean_tol = mean_bias + norm_tolerance(np.trace(cov), n_eff) / np.linalg.norm(mean)  # 4 SE: RMS of ‖m̂-m‖
    var_tol = var_bias + var_tolerance(n_eff)  # 4 SE of each dimension's s²/σ² - 1 (var_err averages them)
    return mean_tol, var_tol


# The bias allowed: the benchmark targets (1% / 3%; uhmc keeps 1-1.5% on the 3-D mean), BENCHMARKS.md.
@pytest.mark.parametrize("product,sampler,mean_bias,var_bias", [
    ("2d", "uhmc", 0.01, 0.03), ("2d", "smc", 0.01, 0.03), ("3d", "uhmc", 0.015, 0.03), ("3d", "smc", 0.01, 0.03)])
def test_defaults_reach_the_target_on_analytic_products(product, sampler, mean_bias, var_bias):
    comp, mean, cov = product_target(product)
    n = 6000
    x, stats = _run(comp, n, sampler)
    err = product_errors(x.numpy(), mean, cov)
    assert stats["evals_per_sample"] <= 300
    n_eff = smc_n_eff(n, stats["final_ess"]) if sampler == "smc" else n  # uhmc: one independent chain per row
    mean_tol, var_tol = _tolerances(mean, cov, n_eff, mean_bias, var_bias)
    assert err["mean_err"] <= mean_tol and err["var_err"] <= var_tol, (err, mean_tol, var_tol)
    ddpm = product_errors(_run(comp, n, "ddpm")[0].numpy(), mean, cov)
    assert ddpm["mean_err"] > mean_tol and ddpm["var_err"] > var_tol  # reverse diffusion misses the band: it can tell


def test_3d_product_closed_form():
    _, mean, cov = product_target("3d")
    prec = sum(np.linalg.inv(np.asarray(c)) for c in PRODUCTS["3d"][1])
    assert np.allclose(np.linalg.inv(cov), prec) and not np.allclose(cov, np.diag(np.diag(cov)))
    assert np.all(np.abs(mean) > 0.5)


def test_fk_increment_is_beta_times_score_inner_product():
    e1, e2 = GaussianMixtureDenoiser.gaussian((1.0, 2.0), 1.0), GaussianMixtureDenoiser.gaussian((-1.0, 0.0), 2.0)
    comp = Composition([e1, e2], (1.0, 1.0), "product")
    x = torch.randn(64, 2, generator=torch.Generator().manual_seed(0))
    ctx = ExpertContext(comp, None, 64, torch.device("cpu"), "smc")
    t, prev = 40, 39
    eps_c, inc = _increment(ctx, x, t, prev)
    tb = torch.full((64,), t)
    s1, s2 = e1.score(x, tb).double(), e2.score(x, tb).double()
    ab = comp.schedule.alphas_cumprod
    beta = 1 - float(ab[t] / ab[prev])
    assert torch.allclose(inc, beta * (s1 * s2).sum(1), rtol=1e-4, atol=1e-6)
    assert torch.allclose(eps_c, comp.eps(x, tb, None), atol=1e-6)
    single = ExpertContext(e1, None, 64, torch.device("cpu"), "smc")
    assert torch.all(_increment(single, x, t, prev)[1].abs() < 1e-9)  # one expert: nothing to correct


def test_expert_eps_reuses_groups_and_sums_to_eps():
    from motioncomp.bench.sampling import random_policies

    pols = random_policies(2, "tiny", horizon=16)
    comp = Composition(pols, (0.7, 0.3), "product")
    x = torch.randn(3, 16, 7, generator=torch.Generator().manual_seed(0))
    t, obs = torch.full((3,), 20), torch.zeros(3, 7)
    terms = comp.expert_eps(x, t, obs)
    assert [w for w, _ in terms] == [0.7, 0.3] and comp.groups[0].kind == "models"
    assert torch.allclose(sum(w * e for w, e in terms), comp.eps(x, t, obs), atol=1e-5)
    assert torch.allclose(terms[1][1], pols[1].eps(x, t, obs), atol=1e-5)


class ObsGaussian:
    """N(obs, var I) with an exact ε (conditioned on obs, per row)."""

    def __init__(self, sign: float, var: float):
        from motioncomp.diffusion.schedule import Schedule

        self.sign, self.var, self.schedule, self.event_shape = sign, var, Schedule(), (2,)

    def eps(self, x, t, obs):
        a = self.schedule.alphas_cumprod[t].to(x.dtype)[:, None]
        return (1 - a).sqrt() * (x - a.sqrt() * self.sign * obs) / (a * self.var + 1 - a)


def test_smc_groups_keep_each_output_with_its_own_obs():
    comp = Composition([ObsGaussian(1.0, 1.0), ObsGaussian(-0.5, 1.0)], (1.0, 1.0), "product")
    obs = torch.tensor([[4.0, 0.0], [0.0, -6.0]]).repeat_interleave(600, 0)[torch.randperm(1200, generator=torch.Generator().manual_seed(1))]
    x, stats = _run(comp, 1200, "smc", obs=obs)
    assert stats["groups"] == 2 and stats["resamplings"] >= 1 and len(stats["ess"]) == 100
    n_eff = smc_n_eff(600, stats["final_ess"])  # per group of 600; final_ess is the smallest group's
    for row in (torch.tensor([4.0, 0.0]), torch.tensor([0.0, -6.0])):
        sel = (obs == row).all(1)
        exact = 0.25 * row  # (obs - 0.5 obs) / 2: the product of N(obs, I) and N(-0.5 obs, I), variance 1/2
        # 4 SE: sqrt(0.5 / n_eff); the other group's mean lies >= 1.8 away
        assert torch.allclose(x[sel].mean(0), exact, rtol=0, atol=mean_tolerance(0.5**0.5, n_eff))
    x2, stats2 = _run(comp, 4, "smc", obs=obs[:4], particles=8)
    assert x2.shape == (4, 2) and stats2["particles"] == 8 and stats2["evals_per_sample"] == 8 * 200


def test_particle_utilities():
    assert [g.tolist() for g in particle_groups(torch.tensor([[1.0], [2.0], [1.0]]), 3)] == [[0, 2], [1]]
    assert particle_groups(None, 4)[0].tolist() == [0, 1, 2, 3]
    assert ess_fraction(torch.zeros(10)) == pytest.approx(1.0)
    assert ess_fraction(torch.tensor([0.0, -1e9, -1e9, -1e9])) == pytest.approx(0.25)
    idx = systematic_resample(torch.log(torch.tensor([0.5, 0.25, 0.25, 0.0])), 4, torch.Generator().manual_seed(0))
    assert sorted(idx.tolist()) == [0, 0, 1, 2]


def test_determinism_registry_and_settings():
    comp, _, _ = product_target("2d")
    for sampler in ("uhmc", "smc"):
        a, b = _run(comp, 50, sampler, seed=3)[0], _run(comp, 50, sampler, seed=3)[0]
        assert torch.equal(a, b) and not torch.equal(a, _run(comp, 50, sampler, seed=4)[0])
        assert SAMPLERS[sampler].records_stats
    assert UhmcOptions().resolve(100) == UhmcOptions(mcmc_steps=2, leapfrog=4, step_scale=4.0, damping=0.9,
                                                     levels=(0, 24))
    assert SmcOptions().resolve(100).levels == (0, 24)
    assert SAMPLERS["smc"].resolve(100, {"particles": 2}) == SmcOptions(particles=2, levels=(0, 24))


class NaNAt:
    def __init__(self, inner, t_bad):
        self.inner, self.t_bad, self.schedule, self.event_shape = inner, t_bad, inner.schedule, inner.event_shape

    def eps(self, x, t, obs):
        e = self.inner.eps(x, t, obs)
        return e * math.inf if int(t[0]) == self.t_bad else e


@pytest.mark.parametrize("sampler,kw,match", [
    ("smc", {"particles": 0}, "smc particles must be a positive integer, got 0"),
    ("smc", {"particles": -2}, "smc particles must be a positive integer"),
    ("smc", {"step_scale": 0.0}, "smc step_scale must be a positive number"),
    ("uhmc", {"step_scale": -1.0}, "uhmc step_scale must be a positive number"),
    ("uhmc", {"damping": 1.0}, "uhmc damping must be in [0, 1)"),
    ("uhmc", {"leapfrog": 0}, "uhmc leapfrog must be a positive integer"),
    ("smc", {"moves": "gibbs"}, "unknown smc moves 'gibbs'"),
    ("smc", {"ess_threshold": 1.5}, "smc ess_threshold must be in [0, 1]"),
    ("uhmc", {"levels": (30, 10)}, "uhmc levels must satisfy"),
])
def test_bad_input_is_one_line(sampler, kw, match):
    comp, _, _ = product_target("2d")
    with pytest.raises(MotioncompError, match=match.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")) as e:
        _run(comp, 4, sampler, **kw)
    assert "\n" not in str(e.value)


def test_nan_weights_name_the_step_and_the_ess():
    e1, e2 = GaussianMixtureDenoiser.gaussian((5.0, 5.0), 1.0), GaussianMixtureDenoiser.gaussian((-5.0, -5.0), 4.0)
    comp = Composition([NaNAt(e1, 37), e2], (1.0, 1.0), "product")
    with pytest.raises(MotioncompError, match=r"smc particle weights became NaN/inf at step 63 \(t=37, ESS before it "
                                              r"[0-9.e-]+;") as e:
        _run(comp, 20, "smc")
    assert "\n" not in str(e.value)
    with pytest.raises(MotioncompError, match=r"uhmc sampling produced NaN/inf at step 63 \(t=37"):
        _run(comp, 20, "uhmc", levels=(0, 10))


def _energy_product(name):
    from motioncomp.toy.energy import GaussianMixtureEnergy

    means, covs, w = PRODUCTS[name]
    comp = Composition([GaussianMixtureEnergy.gaussian(m, np.asarray(c)) for m, c in zip(means, covs)], w, "product")
    _, mean, cov = product_target(name)
    return comp, mean, cov


def test_toy_energy_gradient_is_minus_the_score():
    from motioncomp.toy.energy import GaussianMixtureEnergy

    e = GaussianMixtureEnergy([(1.0, 2.0), (-1.0, 0.0)], [1.0, [[2.0, 0.5], [0.5, 1.0]]])
    x = torch.randn(6, 2, dtype=torch.float64, generator=torch.Generator().manual_seed(0)).requires_grad_(True)
    t = torch.tensor([0, 5, 30, 60, 90, 99])
    (g,) = torch.autograd.grad(e.energy(x, t).sum(), x)
    assert torch.allclose(g, -e.score(x.detach(), t), atol=1e-10)


# Bias allowed: hmc the benchmark targets; mala keeps ~1.6% mean and ~2% variance error (BENCHMARKS.md).
@pytest.mark.parametrize("sampler,mean_bias,var_bias,evals", [("hmc", 0.01, 0.03, 300), ("mala", 0.025, 0.04, 200)])
def test_metropolis_samplers_on_the_energy_product(sampler, mean_bias, var_bias, evals):
    comp, mean, cov = _energy_product("2d")
    n = 3000
    x, stats = _run(comp, n, sampler)
    err = product_errors(x.numpy(), mean, cov)
    mean_tol, var_tol = _tolerances(mean, cov, n, mean_bias, var_bias)  # one independent chain per row: n_eff = n
    assert err["mean_err"] <= mean_tol and err["var_err"] <= var_tol, (err, mean_tol, var_tol)
    # acceptance: 0.985 (hmc) / 0.991 (mala) over 3000 chains; its SE is < 0.001, so both bounds are > 15 SE away
    assert stats["evals_per_sample"] == evals and 0.5 < stats["acceptance"] < 1.0
    assert len(stats["acceptance_by_level"]) == 25
    # acceptance above 0.6: the step is never cut (the lowest level accepts 0.95, > 100 SE above the cut)
    assert set(stats["step_factor_by_level"].values()) == {1.0}
    # an absurd step is rejected almost always, the acceptance rate says so, and the step shrinks level by level
    # (4 seeds at n = 200: acceptance 0 at level 9, 0.88-0.93 at level 0 once the step is cut to 0.02-0.03)
    _, bad = _run(comp, 200, sampler, step_scale=1e4, cap_scale=1e4, levels=(0, 9))
    acc, factor = bad["acceptance_by_level"], bad["step_factor_by_level"]
    assert acc["9"] < 0.2 and factor["9"] == 1.0
    assert min(factor.values()) < 0.1 and acc["0"] > acc["9"]


def test_energy_sampler_on_an_eps_model_is_one_line():
    from motioncomp.bench.sampling import random_policies

    comp, _, _ = product_target("2d")
    with pytest.raises(MotioncompError, match="mala needs energy-parameterised denoisers .* parameterisation 'ε only'"):
        _run(comp, 4, "mala")
    pol = random_policies(1, "tiny", horizon=16)[0]
    pol.model.parameterisation = "v"
    with pytest.raises(MotioncompError, match="hmc needs energy-parameterised denoisers \\(train with "
                                              "--parameterisation energy\\); this one has parameterisation 'v'"):
        sample(pol, 2, obs=torch.zeros(2, 7), sampler="hmc", generator=torch.Generator().manual_seed(0))


def test_energy_parameterisation_of_the_dit():
    from motioncomp.diffusion.eps_model import EpsModel
    from motioncomp.diffusion.policy import Policy
    from motioncomp.diffusion.representation import Representation
    from motioncomp.diffusion.schedule import Schedule
    from motioncomp.model.dit import DiT1D
    from motioncomp.model.presets import get_model_preset

    sched = Schedule()
    torch.manual_seed(0)
    m = EpsModel(DiT1D(get_model_preset("tiny").model_config(16, 7)), sched, "energy")
    x, t, c = torch.randn(3, 16, 7), torch.tensor([3, 40, 90]), torch.randn(3, 7)
    sigma = (1 - sched.alphas_cumprod[t]).sqrt().float()[:, None, None]
    assert torch.allclose(m(x, t, c), sigma * x, atol=1e-6)  # adaLN-Zero: a fresh DiT outputs 0, ε = σ x
    with torch.no_grad():
        for p in m.parameters():
            p.add_(0.05 * torch.randn(p.shape))
    xg = x.clone().requires_grad_(True)
    (g,) = torch.autograd.grad(m.energy(xg, t, c).sum(), xg)
    with torch.inference_mode():
        eps = m(x, t, c)
    assert torch.allclose(eps, sigma * g, atol=1e-5) and not torch.allclose(eps, sigma * x, atol=1e-3)
    m.train()
    loss = (m(x, t, c) - torch.randn_like(x)).square().mean()
    loss.backward()  # double backward through the DiT (math attention kernel)
    assert all(p.grad is not None for p in m.net.parameters() if p.requires_grad)
    pol = Policy(m, sched, Representation.for_robot(), {"robot": "fr3"})
    st: dict = {}
    out = sample(pol, 2, obs=torch.zeros(2, 7), sampler="mala", generator=torch.Generator().manual_seed(0), stats=st,
                 steps=10, levels=(0, 30), mcmc_steps=1)
    assert out.shape == (2, 16, 7) and torch.isfinite(out).all() and st["evals_per_sample"] == 10 + 3
