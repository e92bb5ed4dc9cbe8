"""Composition: weights, nesting, compatibility, batched evaluation, and the closed-form products."""

import numpy as np
import pytest
import torch

from motioncomp.bench.sampling import random_policies
from motioncomp.diffusion.policy import Policy
from motioncomp.diffusion.representation import Representation
from motioncomp.diffusion.schedule import Schedule, ScheduleConfig
from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.composition import Composition, normalise_weights
from motioncomp.sampling.samplers import sample
from motioncomp.toy.analytic import GaussianMixtureDenoiser as G
from motioncomp.toy.analytic import gaussian_product
from stats import DDPM_VAR_BIAS, mean_tolerance, ula_product_tolerances, var_tolerance

A, B, C = G.gaussian([5, 5], 1.0), G.gaussian([-5, -5], 1.0), G.gaussian([0, 3], [0.5, 2.0])


def _xt(n=32, d=2, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.randn(n, d, generator=g) * 3, torch.randint(0, 100, (n,), generator=g)


def test_weight_normalisation_and_validation():
    assert normalise_weights([2, 1, 1], "blend", 3) == [0.5, 0.25, 0.25]
    assert normalise_weights([1, -0.5], "product", 2) == [1.0, -0.5]
    assert normalise_weights([3, -1], "blend", 2) == [1.5, -0.5]
    for w, mode, match in [([1, -1], "blend", "positive sum"), ([-1, -1], "blend", "positive sum"),
                           ([1, float("nan")], "product", "finite"), ([1, float("inf")], "blend", "finite"),
                           ([1], "blend", "got 1 weights for 2"), ([1, 1], "mix", "unknown composition mode"),
                           (["a", 1], "blend", "must be numbers")]:
        with pytest.raises(MotioncompError, match=match):
            normalise_weights(w, mode, 2)


def test_eps_is_the_weighted_sum():
    x, t = _xt()
    for mode, w in [("blend", [2.0, 1.0]), ("product", [1.0, -0.5])]:
        comp = Composition([A, C], w, mode)
        ww = np.array(w) / (sum(w) if mode == "blend" else 1.0)
        expect = ww[0] * A.eps(x, t, None) + ww[1] * C.eps(x, t, None)
        assert torch.allclose(comp.eps(x, t, None), expect, atol=1e-6)
    assert Composition([A, B], [1, 1], "product").positive_weight_sum == 2.0
    assert Composition([A, B], [1, -0.5], "product").positive_weight_sum == 1.0


def test_nested_equals_flat():
    x, t = _xt()
    inner = Composition([A, B], [1.0, 3.0], "blend")  # 0.25, 0.75
    nested = Composition([inner, C], [2.0, 0.5], "product")
    flat = Composition([A, B, C], [0.5, 1.5, 0.5], "product")
    assert nested.leaf_weights == pytest.approx(flat.weights)
    assert torch.allclose(nested.eps(x, t, None), flat.eps(x, t, None), atol=1e-6)
    # and the samples are the same
    a = sample(nested, 50, obs=None, generator=torch.Generator().manual_seed(0))
    b = sample(flat, 50, obs=None, generator=torch.Generator().manual_seed(0))
    assert torch.allclose(a, b, atol=1e-5)


def _policy(horizon=16, robot="fr3", scale=None, schedule=None, seed=0):
    p = random_policies(1, "tiny", horizon, seed=seed)[0]
    rep = p.representation if scale is None else Representation.for_robot(scale=scale)
    return Policy(p.model, schedule or p.schedule, rep, {"robot": robot})


@pytest.mark.parametrize("other,match", [
    (dict(horizon=24), r"horizon differs \(16 vs 24\)"),
    (dict(robot="panda"), r"robot differs \('fr3' vs 'panda'\)"),
    (dict(scale=0.123), r"representation\.scale differs \(\S+ vs 0\.123\)"),
    (dict(schedule=Schedule(ScheduleConfig(num_train_timesteps=50))),
     r"schedule\.num_train_timesteps differs \(100 vs 50\)"),
])
def test_incompatible_policies_fail_in_one_line(other, match):
    with pytest.raises(MotioncompError, match=match) as e:
        Composition([_policy(), _policy(**other, seed=1)], [1, 1], names=["runs/a", "runs/b"])
    assert "cannot compose runs/a with runs/b" in str(e.value) and "\n" not in str(e.value)


def test_schedule_mismatch_without_signatures():
    other = G.gaussian([0, 0], 1.0, schedule=Schedule(ScheduleConfig(beta_schedule="linear")))
    with pytest.raises(MotioncompError, match="schedule.beta_schedule differs"):
        Composition([A, other], [1, 1])


@pytest.mark.parametrize("batching", ["models", "vmap", "loop"])
def test_batched_evaluation_matches_each_policy(batching):
    pols = random_policies(3, "tiny", 16, seed=3)
    x = torch.randn(5, 16, 7, generator=torch.Generator().manual_seed(0))
    t = torch.tensor([0, 10, 50, 98, 99])
    obs = torch.zeros(5, 7) + 0.1
    w = [0.5, -0.25, 1.0]
    comp = Composition(pols, w, "product", batching=batching)
    expect = sum(wi * p.eps(x, t, obs) for wi, p in zip(w, pols))
    assert expect.abs().max() > 1e-3  # the random weights make ε non-trivial
    assert torch.allclose(comp.eps(x, t, obs), expect, atol=1e-5)
    assert [g.kind for g in comp.groups] == [batching]


def test_auto_batching_groups_by_architecture():
    small = random_policies(2, "tiny", 16)
    mixed = Composition(small + [_policy()], [1, 1, 1], "blend")
    assert [g.kind for g in mixed.groups] == ["models"] and len(mixed.groups[0].experts) == 3
    with_analytic = Composition([A, B], [1, 1])
    assert [g.kind for g in with_analytic.groups] == ["loop"]


def test_blend_of_equal_variance_gaussians_closed_form():
    n = 2000
    for sampler in ("ddpm", "ula"):
        for w in [(1, 1), (2, 1), (1, 2)]:
            comp = Composition([A, B], w, "blend")
            x = sample(comp, n, obs=None, sampler=sampler, generator=torch.Generator().manual_seed(1)).double()
            exact, ones = 5.0 * (w[0] - w[1]) / sum(w), torch.ones(2, dtype=torch.float64)
            assert torch.all((x.mean(0) - exact).abs() < mean_tolerance(x.std(0), n)), (sampler, w, x.mean(0))  # 4 SE
            rtol = var_tolerance(n) + (DDPM_VAR_BIAS if sampler == "ddpm" else 0.0)  # 4 SE (+ ddpm's known bias)
            assert torch.allclose(x.var(0), ones, rtol=rtol, atol=0), (sampler, w, x.var(0))


def test_product_of_unequal_gaussians_needs_ula():
    A4 = G.gaussian([-5, -5], 4.0)
    mean, cov = gaussian_product([[5, 5], [-5, -5]], [1.0, 4.0], [1, 1])
    assert np.allclose(mean, 3.0) and np.allclose(cov, 0.8 * np.eye(2))
    comp, n = Composition([A, A4], [1, 1], "product"), 2000
    ula = sample(comp, n, obs=None, sampler="ula", generator=torch.Generator().manual_seed(0)).double()
    ddpm = sample(comp, n, obs=None, sampler="ddpm", generator=torch.Generator().manual_seed(0)).double()
    # ULA's known bias on this product, plus 4 SE of noise
    mean_tol, var_tol = ula_product_tolerances(n)
    assert torch.all((ula.mean(0) / 3.0 - 1).abs() < mean_tol) and torch.all((ula.var(0) / 0.8 - 1).abs() < var_tol)
    # reverse diffusion is off by ~28% (mean) and ~33% (variance): outside both bands by > 4 of its own SE
    assert torch.all((ddpm.mean(0) / 3.0 - 1).abs() > mean_tol) and torch.all((ddpm.var(0) / 0.8 - 1).abs() > var_tol)



@pytest.mark.parametrize("sampler", ["ddpm", "ddim", "ula", "uhmc", "smc"])
@pytest.mark.parametrize("weights", [(1.0, 1.0), (2.0, 1.0), (0.7, 0.7)])
def test_the_last_step_of_a_product_leaves_no_noise_where_the_data_has_none(sampler, weights):
    # Both experts' data has (almost) no spread along y, so the target does not either. The composed ε
    # counts the noise there sum(w) times; without dividing it out at the last step, y keeps noise of
    # the last level's size (σ ≈ 0.04 at t = 1 of 50 levels on squaredcos T = 100).
    flat = [G.gaussian([1.0, 0.0], [1.0, 1e-8]), G.gaussian([-1.0, 0.0], [1.0, 1e-8])]
    comp = Composition(flat, weights, "product")
    assert comp.weight_sum == pytest.approx(sum(weights))
    x = sample(comp, 500, obs=None, sampler=sampler, steps=50,
               generator=torch.Generator().manual_seed(0)).double()
    # 1e-3 is 10 SD of the target along y (SD <= 1e-4): no draw of 500 gets there by chance (p ~ 1e-20)
    assert x[:, 1].abs().max() < 1e-3, (sampler, x[:, 1].abs().max())
    # DDIM's deterministic flow on a summed score collapses the spread, and SMC's one group of 500 particles
    # ends in copies of a few; the others keep it.
    if sampler not in ("ddim", "smc"):  # the target's variance along x is 1/sum(w) (0.33-0.71); SE(s²)/σ² = 6%
        assert 0.1 < x[:, 0].var() < 2.0


def test_a_blend_last_step_is_unchanged():
    comp = Composition([A, B], [2, 1], "blend")
    assert comp.weight_sum == pytest.approx(1.0)
    from motioncomp.sampling.steps import StepContext
    assert StepContext(comp, None, 4, torch.device("cpu"), "ddpm").final_scale is None

class _Shift:
    """An analytic expert that offers group evaluation: ε = x - mu, grouped by dimension."""

    groups_built: list = []

    def __init__(self, mu):
        self.mu, self.schedule, self.event_shape = torch.tensor(mu), Schedule(), (len(mu),)

    def eps(self, x, t, obs):
        return x - self.mu

    def batch_key(self):
        return len(self.mu)

    @classmethod
    def eps_group(cls, experts, weights, batching):
        cls.groups_built.append((len(experts), batching))

        class Group:
            kind = "shift"

            def __init__(self):
                self.experts, self.weights = list(experts), list(weights)

            def weighted_eps(self, x, t, obs):
                return sum(weights) * x - sum(w * e.mu for w, e in zip(weights, experts))

        return Group()


def test_group_evaluation_goes_through_the_protocol():
    x, t = _xt()
    a, b, c = _Shift([1.0, 2.0]), _Shift([-3.0, 0.5]), _Shift([0.0, 1.0])
    _Shift.groups_built.clear()
    comp = Composition([a, A, b], [0.5, 1.0, 2.0], "product", batching="vmap")
    assert [g.kind for g in comp.groups] == ["shift", "loop"] and comp.groups[0].experts == [a, b]
    assert _Shift.groups_built == [(2, "vmap")]
    expect = 0.5 * a.eps(x, t, None) + 1.0 * A.eps(x, t, None) + 2.0 * b.eps(x, t, None)
    assert torch.allclose(comp.eps(x, t, None), expect, atol=1e-5)
    assert [g.kind for g in Composition([a, c], [1, 1], batching="loop").groups] == ["loop"]


def test_a_registered_sampler_is_one_entry(monkeypatch):
    from motioncomp.sampling import registry

    monkeypatch.setitem(registry.SAMPLERS, "ancestral", registry.Sampler("motioncomp.sampling.ddpm", "ddpm"))
    a = sample(A, 8, obs=None, sampler="ancestral", generator=torch.Generator().manual_seed(0))
    b = sample(A, 8, obs=None, sampler="ddpm", generator=torch.Generator().manual_seed(0))
    assert torch.equal(a, b)
    with pytest.raises(MotioncompError, match="eta applies to the ddim sampler only, not 'ancestral'"):
        sample(A, 8, obs=None, sampler="ancestral", eta=0.5, generator=torch.Generator())
