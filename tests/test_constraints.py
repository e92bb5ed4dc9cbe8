"""Constraints as experts: composed with a prior, every sampler moves samples out of an obstacle and to a goal."""

import numpy as np
import pytest
import torch

from motioncomp.constraints import ConstraintExpert, PointCost, constrain, scene_constraints
from motioncomp.constraints.costs import ClearanceCost, JointLimitCost, ee_positions
from motioncomp.diffusion.representation import Representation
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.kinematics import default_fk
from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.composition import Composition
from motioncomp.sampling.samplers import sample
from motioncomp.scene import Scene, Sphere
from motioncomp.scene.arm import min_clearance
from motioncomp.toy.trajectory_prior import GaussianTrajectories
from stats import DDPM_VAR_BIAS, mean_tolerance, var_tolerance

H = 16
SAMPLERS = {"ddpm": {}, "ddim": {}, "ula": {"mcmc_steps": 1}, "uhmc": {"mcmc_steps": 1, "leapfrog": 2},
            "smc": {"particles": 2, "mcmc_steps": 1}, "mala": {"mcmc_steps": 1}, "hmc": {"mcmc_steps": 1, "leapfrog": 2}}


@pytest.fixture(scope="module")
def world():
    """A straight joint-space motion from home as the prior's mean, and a 4 cm ball on its hand path halfway."""
    rep = Representation.for_robot(kind="bspline:6", horizon=H)
    q0 = home_qpos()
    s = np.linspace(0, 1, H + 1)[:, None]
    q = q0 + s * np.array([0.6, 0.4, 0, 0.4, 0, 0.0, 0])
    prior = GaussianTrajectories(rep, rep.encode(q[None])[0], 0.05)
    ee = default_fk().ee(q)
    return prior, Scene((Sphere(tuple(ee[H // 2]), 0.04),)), ee[-1]


def _obs(n):
    return torch.tensor(np.tile(home_qpos(), (n, 1)), dtype=torch.float32)


def _decode(prior, x, obs):
    return prior.representation.decode(x.double(), obs.double())


@pytest.mark.parametrize("sampler", list(SAMPLERS))
def test_every_sampler_avoids_the_obstacle(world, sampler):
    prior, scene, _ = world
    n, obs = 4, _obs(4)
    opts = SAMPLERS[sampler]
    free = sample(prior, n, obs=obs, sampler=sampler, generator=torch.Generator().manual_seed(0), **opts)
    comp = constrain(prior, scene_constraints(prior, scene), [1.0])
    x = sample(comp, n, obs=obs, sampler=sampler, generator=torch.Generator().manual_seed(0), **opts)
    before = min_clearance(scene, _decode(prior, free, obs)).min(1).values
    after = min_clearance(scene, _decode(prior, x, obs)).min(1).values
    assert (before < -0.03).all()  # the prior's samples go through the ball
    assert (after > 0).all(), after  # every constrained sample clears it


@pytest.mark.parametrize("sampler", list(SAMPLERS))
def test_goal_constraint_reaches_the_goal(world, sampler):
    prior, _, end = world
    goal = end + np.array([0.0, 0.06, 0.0])
    n, obs, opts = 4, _obs(4), SAMPLERS[sampler]
    comp = constrain(prior, scene_constraints(prior, goal=goal, goal_tolerance=0.005), [1.0])
    x = sample(comp, n, obs=obs, sampler=sampler, generator=torch.Generator().manual_seed(1), **opts)
    free = sample(prior, n, obs=obs, sampler=sampler, generator=torch.Generator().manual_seed(1), **opts)
    err = lambda x: np.linalg.norm(default_fk().ee(_decode(prior, x, obs)[:, -1].numpy()) - goal, axis=1)  # noqa: E731
    # the prior (spread 0.05 units) pulls back at every level, so the goal is approached, not met exactly: every
    # sampler takes the mean end-point error down by at least a third (here it ends at 0.26-0.47 of the prior's,
    # mala/hmc with one Metropolis step at 0.65-0.70, over seeds 1 and 2), ddpm each sample by 2.5x
    assert (err(free) > 0.04).all() and err(x).mean() < err(free).mean() * 2 / 3, (err(free), err(x))
    if sampler == "ddpm":
        assert (err(x) < err(free) / 2.5).all(), (err(free), err(x))


def test_a_constraint_counts_zero_in_the_weight_sum_and_refuses_negative_weights(world):
    prior, scene, _ = world
    (c,) = scene_constraints(prior, scene)
    comp = Composition([prior, c], [1.0, 3.0], mode="product")
    assert comp.weight_sum == 1.0 and comp.positive_weight_sum == 1.0 and len(comp.guides) == 1
    with pytest.raises(MotioncompError, match="a negated constraint is an attractor"):
        Composition([prior, c], [1.0, -1.0], mode="product")
    with pytest.raises(MotioncompError, match="a negated constraint is an attractor"):
        constrain(prior, [c], [-0.5])


def test_constraint_eps_is_zero_on_noisy_levels_and_moves_x0_by_the_guided_steps(world):
    prior, scene, _ = world
    c = ConstraintExpert(ClearanceCost(scene), prior, steps=3, levels=0.3)
    obs = _obs(2)
    x = prior.mean.expand(2, -1, -1).clone()
    assert torch.equal(c.eps(x, torch.full((2,), 50), obs), torch.zeros_like(x))
    t = torch.full((2,), 10)
    prior_eps = prior.eps(x, t, obs)
    with torch.inference_mode():  # as the samplers call it
        e = c.eps_given(x, t, obs, prior_eps)
    a = float(prior.schedule.alphas_cumprod[10])
    x0 = (x - (1 - a) ** 0.5 * prior_eps) / a ** 0.5
    guided = (x - (1 - a) ** 0.5 * (prior_eps + e)) / a ** 0.5
    torch.testing.assert_close(guided.double(), c.guided_x0(x0, obs), atol=1e-5, rtol=0)
    cost = lambda z: c.trajectory_cost(z, obs)  # noqa: E731
    assert (cost(guided) < cost(x0)).all()


def test_costs_vanish_inside_the_constraints_and_grow_outside():
    q = torch.tensor(np.tile(home_qpos(), (1, 3, 1)))
    ee = ee_positions(q[:, -1])[0].numpy()
    np.testing.assert_allclose(ee, default_fk().ee(home_qpos()), atol=1e-12)
    assert PointCost(ee + [0.005, 0, 0], tolerance=0.01)(q).item() == 0.0
    np.testing.assert_allclose(PointCost(ee + [0.03, 0, 0], tolerance=0.01)(q).item(), 4.0)  # (3 cm - 1 cm)² in cm²
    assert JointLimitCost(0.05)(q).item() == 0.0
    far = Scene((Sphere((2.0, 0, 0), 0.1),))
    assert ClearanceCost(far)(q).item() == 0.0


def test_smc_twist_reaches_the_tilted_target_where_the_drift_alone_does_not():
    """Prior N(0, s²) on the last control point of joint 1, cost κ (scale·x − d)²: the target p·exp(−C) is the
    Gaussian N(m, v) of precision 1/s² + 2κ scale² and mean v (2κ scale d). With a small guidance step the
    drift barely moves the samples; smc's potential must do the rest."""
    rep = Representation.for_robot(kind="bspline:4", horizon=8)
    s, scale, d = 0.3, rep.scale, 0.25
    kappa = 1.0 / (2 * scale ** 2 * s ** 2)  # the cost's curvature equals the prior's: m = 0.5 at d = 0.25
    prior = GaussianTrajectories(rep, np.zeros((4, 7)), s)
    q0 = torch.tensor(home_qpos())

    def cost(q):
        return kappa * (q[:, -1, 0] - q0[0] - d) ** 2

    c = ConstraintExpert(cost, prior, steps=1, step_size=1e-4, levels=0.3)
    var = 1.0 / (1 / s ** 2 + 2 * kappa * scale ** 2)
    mean = var * 2 * kappa * scale * d
    n = 512  # equal q0 rows: one particle group of n
    obs = _obs(n)
    comp = Composition([prior, c], [1.0, 1.0], mode="product")
    stats = {}
    x = sample(comp, n, obs=obs, sampler="smc", generator=torch.Generator().manual_seed(0), stats=stats)
    drift = sample(comp, n, obs=obs, sampler="ddpm", generator=torch.Generator().manual_seed(0))
    got, moved = float(x[:, -1, 0].mean()), float(drift[:, -1, 0].mean())
    # the smc estimate's standard error: sqrt(var / ESS), ESS >= the smallest ESS after the last resampling
    se = (var / max(min(stats["ess"][-25:]) * n, 1.0)) ** 0.5
    assert abs(got - mean) < 4 * se + 0.02, (got, mean, se)  # 4 SE, plus 0.02 for the Euler-discretised weights
    assert abs(moved - mean) > 0.3  # the drift alone stays near the prior's mean 0


@pytest.mark.parametrize("sampler", ["mala", "hmc"])
def test_metropolis_samplers_reach_the_tilted_target_through_the_constraint_energy(sampler):
    """The set-up of the smc test above: prior N(0, s²), cost κ (scale·x − d)², target N(0.5, s²/2). mala and hmc
    accept or reject on the prior's energy plus the constraint's, so they end at the target, where the guidance
    drift alone (ddpm, a tiny step) stays at the prior's mean."""
    rep = Representation.for_robot(kind="bspline:4", horizon=8)
    s, scale, d = 0.3, rep.scale, 0.25
    kappa = 1.0 / (2 * scale ** 2 * s ** 2)
    prior = GaussianTrajectories(rep, np.zeros((4, 7)), s)
    q0 = torch.tensor(home_qpos())
    c = ConstraintExpert(lambda q: kappa * (q[:, -1, 0] - q0[0] - d) ** 2, prior, steps=1, step_size=1e-4)
    var = 1.0 / (1 / s ** 2 + 2 * kappa * scale ** 2)
    mean = var * 2 * kappa * scale * d
    n = 512
    comp = Composition([prior, c], [1.0, 1.0], mode="product")
    x = sample(comp, n, obs=_obs(n), sampler=sampler, generator=torch.Generator().manual_seed(0))[:, -1, 0].double()
    drift = sample(comp, n, obs=_obs(n), sampler="ddpm", generator=torch.Generator().manual_seed(0))
    assert abs(float(x.mean()) - mean) < mean_tolerance(var ** 0.5, n), float(x.mean())  # 4 SE (0.037)
    # 4 SE of a sample variance, plus the DDPM-step variance bias (tests/stats.py)
    assert abs(float(x.var()) / var - 1) < var_tolerance(n) + DDPM_VAR_BIAS, float(x.var())
    assert abs(float(drift[:, -1, 0].mean()) - mean) > 0.3


def test_a_constrained_energy_composition_offers_the_metropolis_samplers(world):
    from motioncomp.sampling.registry import SAMPLERS, supported_samplers

    prior, scene, _ = world
    assert supported_samplers(constrain(prior, scene_constraints(prior, scene), [1.0])) == tuple(SAMPLERS)
