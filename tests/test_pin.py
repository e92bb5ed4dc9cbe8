"""End pinning (motioncomp.sampling.pin): pinned rows exact under every sampler, free rows as the analytic
conditional where the sampler's MCMC moves equilibrate them, the B-spline end at rest, the guidance kept off the
pinned rows, and a one-line refusal where a sampler cannot pin."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from motioncomp.diffusion.schedule import Schedule
from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.composition import Composition
from motioncomp.sampling.pin import EndPin, end_pin
from motioncomp.sampling.samplers import sample
from motioncomp.toy.analytic import GaussianMixtureDenoiser
from stats import mean_tolerance, var_tolerance

SCHED = Schedule()
# Four rows of one joint, correlated like neighbouring states of a path.
COV = np.array([[1.0, 0.8, 0.5, 0.3], [0.8, 1.0, 0.8, 0.5], [0.5, 0.8, 1.0, 0.8], [0.3, 0.5, 0.8, 1.0]])
GOAL = np.array([1.5, 1.5])


class Rows:
    """A Gaussian over (rows, 1) samples: the (B, rows) analytic denoiser reshaped."""

    def __init__(self, cov, rows: int):
        self.g = GaussianMixtureDenoiser.gaussian(np.zeros(rows), cov, SCHED)
        self.schedule, self.event_shape, self.clip_range = SCHED, (rows, 1), None

    def eps(self, x, t, obs):
        return self.g.eps(x.reshape(x.shape[0], -1), t).reshape(x.shape)


def _pinned(cov, n: int, goal=GOAL, active=None) -> Composition:
    value = torch.as_tensor(np.tile(np.asarray(goal)[None, :, None], (n, 1, 1)))
    return Composition([Rows(cov, len(cov))], [1.0], "product", pin=EndPin(value, active))


def _draw(den, n: int, sampler: str, seed: int = 0, **options) -> np.ndarray:
    x = sample(den, n, obs=torch.zeros(n, 1), sampler=sampler, steps=None if sampler != "ddim" else 20,
               generator=torch.Generator().manual_seed(seed), **options)
    return x[:, :, 0].numpy()


@pytest.mark.parametrize("sampler", ["ddpm", "ddim", "ula", "uhmc", "smc"])
def test_every_sampler_returns_the_pinned_rows_exactly_and_leaves_unpinned_samples_alone(sampler):
    n = 64
    active = torch.arange(n) % 2 == 0
    x = _draw(_pinned(COV, n, active=active), n, sampler, mcmc_steps=2) if sampler == "ula" else \
        _draw(_pinned(COV, n, active=active), n, sampler)
    assert np.array_equal(x[::2, 2:], np.tile(GOAL.astype(np.float32), (n // 2, 1)))  # exactly the goal
    assert np.abs(x[1::2, 2:] - GOAL).min() > 0  # inactive rows are free draws
    if sampler in ("ddpm", "ddim"):  # no resampling: an inactive sample is the unpinned sampler's own draw
        free = Composition([Rows(COV, 4)], [1.0], "product")
        y = _draw(free, n, sampler)
        assert np.array_equal(x[1::2], y[1::2])


@pytest.mark.parametrize("sampler", ["ula", "uhmc", "smc"])
def test_annealed_mcmc_with_a_pin_samples_the_analytic_conditional(sampler):
    """Gaussian conditioning: the free rows given the pinned ones are N(Σ_ab Σ_bb⁻¹ b, Σ_aa − Σ_ab Σ_bb⁻¹ Σ_ba).

    Measured at n = 4000 (seed 0): ula means 0.647, 1.074 (exact 0.667, 1.083), variances 0.758, 0.332
    (exact 0.722, 0.306); uhmc 0.676, 1.093 / 0.734, 0.318; smc 0.663, 1.080 / 0.757, 0.340. The variance allowance
    is ULA's known stationary inflation in stiff directions on the last levels (docs/samplers.md), 10%."""
    n = 4000
    s_ab, s_bb = COV[:2, 2:], COV[2:, 2:]
    mean = s_ab @ np.linalg.solve(s_bb, GOAL)
    var = np.diag(COV[:2, :2] - s_ab @ np.linalg.solve(s_bb, s_ab.T))
    x = _draw(_pinned(COV, n), n, sampler)[:, :2]
    n_eff = n / 2 if sampler == "smc" else n  # smc's outputs share ancestors: half the draws, conservatively
    assert np.all(np.abs(x.mean(0) - mean) < mean_tolerance(np.sqrt(var), n_eff))
    assert np.all(np.abs(x.var(0) / var - 1) < 0.10 + var_tolerance(n_eff))


def test_independent_rows_keep_the_prior_under_a_pin():
    """With no correlation the pin carries no information: the free rows stay N(0, 1) (ddpm, 4 SE + its variance bias)."""
    from stats import DDPM_VAR_BIAS

    n = 3000
    x = _draw(_pinned(np.eye(4), n), n, "ddpm")[:, :2]
    assert np.all(np.abs(x.mean(0)) < mean_tolerance(1.0, n))
    assert np.all(np.abs(x.var(0) - 1) < DDPM_VAR_BIAS + var_tolerance(n))


def test_a_bspline_pin_ends_at_the_goal_at_rest():
    """Three equal last control points: the decoded path ends at q_goal with zero velocity and acceleration."""
    from motioncomp.diffusion.representation import Representation

    rep = Representation.for_robot(kind="bspline", horizon=64)
    rng = np.random.default_rng(0)
    q0, q_goal = rng.normal(0, 0.3, (5, 7)), rng.normal(0, 0.3, (5, 7))
    pin = end_pin(rep, q_goal, q0)
    assert pin.rows == 3
    x = pin.apply(torch.as_tensor(rng.normal(0, 1, (5, rep.coeffs, 7)))).numpy()
    q = rep.decode(x, q0)
    assert np.allclose(q[:, -1], q_goal, atol=1e-12)
    from scipy.interpolate import BSpline

    from motioncomp.diffusion.bases import DEGREE, clamped_knots

    for i in range(5):  # the continuous curve's end derivatives
        ctrl = np.concatenate([q0[i][None], q0[i] + rep.scale * x[i]])
        curve = BSpline(clamped_knots(len(ctrl)), ctrl, DEGREE)
        assert np.allclose(curve(1.0), q_goal[i], atol=1e-12)
        assert np.abs(curve.derivative(1)(1.0)).max() < 1e-9 and np.abs(curve.derivative(2)(1.0)).max() < 1e-9
        assert np.abs(curve.derivative(1)(0.5)).max() > 1e-3  # the interior moves


def test_a_pin_tiles_over_particles_and_refuses_a_batch_it_does_not_fit():
    pin = EndPin(torch.ones(2, 1, 3))
    x = pin.apply(torch.zeros(6, 4, 3))  # smc: 3 particles per row
    assert torch.equal(x[:, -1], torch.ones(6, 3)) and torch.equal(x[:, :-1], torch.zeros(6, 3, 3))
    with pytest.raises(MotioncompError, match="does not fit"):
        pin.apply(torch.zeros(5, 4, 3))


def test_guidance_moves_only_the_free_rows():
    """A cost that pulls every state: the guided x0 of a pinned expert keeps the goal's rows, and its ε is 0 there."""
    from motioncomp.constraints.expert import ConstraintExpert
    from motioncomp.diffusion.policy import Policy
    from motioncomp.diffusion.representation import Representation
    from motioncomp.model.dit import DiT1D, DiTConfig

    rep = Representation.for_robot(kind="bspline", horizon=64)
    policy = Policy(DiT1D(DiTConfig(horizon=rep.coeffs, dof=7, patch=4, hidden=32, depth=1, heads=2)), Schedule(),
                    rep, {"robot": "fr3"})
    expert = ConstraintExpert(lambda q: (q[:, 1:] - 1.0).square().flatten(1).sum(1), policy, steps=4, step_size=0.05)
    q0 = torch.zeros(4, 7)
    goal = end_pin(rep, np.full((4, 7), 0.2), q0.numpy())
    Composition([policy, expert], [1.0, 1.0], "product", pin=goal)
    x = torch.randn(4, rep.coeffs, 7, generator=torch.Generator().manual_seed(0))
    guided = expert.guided_x0(goal.apply(x), q0)
    assert torch.allclose(guided[:, -3:], torch.full((4, 3, 7), 0.2 / rep.scale, dtype=torch.float64))
    assert (guided[:, :-3] - x[:, :-3].double()).abs().min() > 0  # the interior moved
    eps = expert.eps_given(x, torch.full((4,), 10), q0, torch.zeros_like(x))
    assert torch.equal(eps[:, -3:], torch.zeros(4, 3, 7))


def test_metropolis_samplers_refuse_a_pin():
    with pytest.raises(MotioncompError, match="cannot pin the end"):
        sample(_pinned(COV, 4), 4, obs=torch.zeros(4, 1), sampler="mala", generator=torch.Generator().manual_seed(0))
