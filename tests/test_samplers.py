"""Samplers: parity with diffusers, closed forms on analytic Gaussians, determinism, the NaN guard, bad input."""

import math

import numpy as np
import pytest
import torch
from diffusers import DDIMScheduler, DDPMScheduler

from motioncomp.diffusion.schedule import Schedule, ScheduleConfig
from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.ddim import ddim
from motioncomp.sampling.ddpm import ddpm
from motioncomp.sampling.samplers import sample
from motioncomp.sampling.steps import trailing_timesteps
from motioncomp.sampling.options import UlaOptions
from motioncomp.sampling.ula import curvature_bound, step_size
from motioncomp.toy.analytic import GaussianMixtureDenoiser
from stats import DDPM_VAR_BIAS, mean_tolerance, var_tolerance

SCHED = Schedule()


class Wiggly:
    """A nonlinear, t-dependent ε so that parity checks exercise every coefficient."""

    def __init__(self, clip=None, nan_at=None):
        self.schedule, self.clip_range, self.event_shape, self.nan_at = SCHED, clip, (8, 7), nan_at

    def eps(self, x, t, obs):
        out = torch.tanh(0.7 * x + 0.01 * t.float()[:, None, None]) + 0.1 * torch.sin(3 * x)
        if self.nan_at is not None and int(t[0]) == self.nan_at:
            out = out * float("nan")
        return out


def _diffusers_run(d, x, scheduler, steps, seed, **step_kw):
    scheduler.set_timesteps(steps)
    g = torch.Generator().manual_seed(seed)
    for t in scheduler.timesteps:
        x = scheduler.step(d.eps(x, t.repeat(x.shape[0]), None), t, x, generator=g, **step_kw).prev_sample
    return x


@pytest.mark.parametrize("clip", [None, 1.0])
def test_ddpm_matches_diffusers_step(clip):
    d = Wiggly(clip)
    x_T = torch.randn(6, 8, 7, generator=torch.Generator().manual_seed(0))
    ours = ddpm(d, x_T, generator=torch.Generator().manual_seed(1))
    ref_sched = SCHED.diffusers_scheduler(DDPMScheduler, clip_sample=clip is not None, clip_sample_range=clip or 1.0)
    ref = _diffusers_run(d, x_T, ref_sched, SCHED.T, 1)
    # diffusers keeps ᾱ in float32; without clipping 1/sqrt(ᾱ_99) ≈ 2000 amplifies that rounding
    scale = ref.abs().max().item()
    assert (ours - ref).abs().max().item() <= (1e-5 if clip else 1e-5 * max(scale, 1.0) + 1e-3)
    assert not torch.equal(ours, x_T)


@pytest.mark.parametrize("clip,eta,steps", [(1.0, 0.0, 10), (1.0, 0.5, 10), (None, 0.0, 20), (1.0, 1.0, 5)])
def test_ddim_matches_diffusers_trailing(clip, eta, steps):
    d = Wiggly(clip)
    x_T = torch.randn(6, 8, 7, generator=torch.Generator().manual_seed(2))
    ours = ddim(d, x_T, generator=torch.Generator().manual_seed(3), steps=steps, eta=eta)
    ref_sched = SCHED.diffusers_scheduler(DDIMScheduler, clip_sample=clip is not None, clip_sample_range=clip or 1.0,
                                          timestep_spacing="trailing")
    ref = _diffusers_run(d, x_T, ref_sched, steps, 3, eta=eta)
    assert torch.allclose(ours, ref, atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize("steps", [1, 3, 10, 30, 100])
def test_trailing_grid_is_diffusers(steps):
    s = SCHED.diffusers_scheduler(DDIMScheduler, timestep_spacing="trailing")
    s.set_timesteps(steps)
    assert trailing_timesteps(SCHED.T, steps) == s.timesteps.tolist()


def test_determinism_and_seed_dependence():
    d = Wiggly(1.0)
    runs = {}
    for sampler, kw in [("ddpm", {}), ("ddim", {"eta": 0.3}), ("ula", {"mcmc_steps": 1})]:
        a = sample(d, 5, obs=None, sampler=sampler, generator=torch.Generator().manual_seed(7), steps=10, **kw)
        b = sample(d, 5, obs=None, sampler=sampler, generator=torch.Generator().manual_seed(7), steps=10, **kw)
        c = sample(d, 5, obs=None, sampler=sampler, generator=torch.Generator().manual_seed(8), steps=10, **kw)
        assert a.shape == (5, 8, 7) and torch.equal(a, b) and not torch.equal(a, c)
        assert a.abs().max() <= 1.0 + 1e-6 or sampler == "ula"  # clipped x0 at the last step
        runs[sampler] = a
    assert not torch.equal(runs["ddpm"], runs["ula"])


def test_ddim_eta0_is_deterministic_given_x_T():
    d = Wiggly(1.0)
    x_T = torch.randn(4, 8, 7, generator=torch.Generator().manual_seed(0))
    a = ddim(d, x_T, generator=torch.Generator().manual_seed(1), steps=10)
    b = ddim(d, x_T, generator=torch.Generator().manual_seed(2), steps=10)
    assert torch.equal(a, b)


@pytest.mark.parametrize("sampler,nan_t", [("ddpm", 37), ("ddim", 49), ("ula", 20)])
def test_nan_guard_names_the_step(sampler, nan_t):
    d = Wiggly(None, nan_at=nan_t)
    steps = 10 if sampler == "ddim" else None
    with pytest.raises(MotioncompError, match=rf"{sampler} sampling produced NaN/inf at step \d+ \(t={nan_t}"):
        sample(d, 3, obs=None, sampler=sampler, steps=steps, generator=torch.Generator().manual_seed(0),
               **({"mcmc_steps": 1} if sampler == "ula" else {}))


@pytest.mark.parametrize("sampler,kw", [("ddpm", {}), ("ddim", {"steps": 50}), ("ula", {})])
def test_single_gaussian_closed_form(sampler, kw):
    n, var = 3000, torch.tensor([0.25, 1.5], dtype=torch.float64)
    d = GaussianMixtureDenoiser.gaussian([2.0, -1.0], var.tolist())
    x = sample(d, n, obs=None, sampler=sampler, generator=torch.Generator().manual_seed(0), **kw).double()
    assert torch.all((x.mean(0) - torch.tensor([2.0, -1.0])).abs() < mean_tolerance(var.sqrt(), n))  # 4 SE
    bias = 0.0 if sampler == "ula" else DDPM_VAR_BIAS  # ula's Langevin steps remove the reverse chain's bias
    assert torch.allclose(x.var(0), var, rtol=bias + var_tolerance(n), atol=0)  # 4 SE: SE(s²)/σ² = sqrt(2/(n-1))


def test_ula_step_size_cap_and_defaults():
    d = GaussianMixtureDenoiser.gaussian([0.0], [1.0])
    T = SCHED.T
    assert UlaOptions().resolve(T).levels == (0, T // 2 - 1)
    for t in (0, 1, 4, 5, 50, T - 1):
        eta = step_size(d, t, 4.0, None, True)
        kappa = 0.25 if t < 5 else 1.0  # a quarter of the cap on the last 5% of the levels
        assert eta <= kappa / curvature_bound(d, t) + 1e-15
        assert eta == pytest.approx(min(4.0 * float(SCHED.betas[t]), kappa * (1 - float(SCHED.alphas_cumprod[t]))))
    assert step_size(d, T - 1, 4.0, None, False) == pytest.approx(4 * 0.999)
    assert step_size(d, 50, 4.0, 1e-3, False) == 1e-3
    s = UlaOptions().resolve(T)
    assert s.levels == (0, 49) and s.mcmc_steps == 10 and s.step_scale == 4.0 and s.stable and s.max_step is None



@pytest.mark.parametrize("t,inflation", [(1, 1 / (1 - 0.25 / 2)), (3, 1 / (1 - 0.25 / 2))])
def test_ula_variance_inflation_in_a_stiff_direction_on_the_last_levels(t, inflation):
    # Data without spread: p_t = N(0, 1 - ᾱ_t) exactly, the curvature bound. ULA with η = κ / bound has
    # stationary variance (1 - ᾱ_t) / (1 - κ/2); κ = 1/4 on the last levels (1.14x instead of 2x).
    from motioncomp.sampling.steps import NoiseSource, StepContext
    from motioncomp.sampling.ula import langevin_steps

    d = GaussianMixtureDenoiser.gaussian([0.0], [1e-10])
    ctx = StepContext(d, None, 20000, torch.device("cpu"), "ula")
    var_t = 1 - float(SCHED.alphas_cumprod[t])
    gen = torch.Generator().manual_seed(0)
    x = math.sqrt(var_t) * torch.randn(20000, 1, generator=gen)
    with torch.inference_mode():
        x = langevin_steps(ctx, x, t, 30, step_size(d, t, 4.0, None, True), NoiseSource(gen, torch.device("cpu")))
    assert float(x.var()) / var_t == pytest.approx(inflation, rel=var_tolerance(20000))  # 4.0 SE: sqrt(2/n) = 1%

def test_ula_with_zero_mcmc_steps_is_ddpm():
    d = Wiggly(1.0)
    a = sample(d, 4, obs=None, sampler="ula", mcmc_steps=0, generator=torch.Generator().manual_seed(0))
    b = sample(d, 4, obs=None, sampler="ddpm", generator=torch.Generator().manual_seed(0))
    assert torch.equal(a, b)


def test_custom_schedule_and_short_ddpm():
    sched = Schedule(ScheduleConfig(num_train_timesteps=50, beta_schedule="linear", beta_end=0.2))  # ᾱ_T ≈ 0.006
    d = GaussianMixtureDenoiser.gaussian([1.0, 1.0], 1.0, schedule=sched)
    x = sample(d, 2000, obs=None, sampler="ddpm", steps=25, generator=torch.Generator().manual_seed(0))
    assert x.shape == (2000, 2) and (x.mean(0) - 1).abs().max() < mean_tolerance(1.0, 2000)  # 4 SE (= 0.089)


@pytest.mark.parametrize("kwargs,match", [
    ({"sampler": "euler"}, "unknown sampler 'euler'"),
    ({"n": 0}, "n must be a positive integer"),
    ({"eta": 0.5}, "eta applies to the ddim sampler only"),
    ({"mcmc_steps": 3}, "mcmc_steps applies to the ula, uhmc, smc, mala, hmc samplers, not 'ddpm'"),
    ({"sampler": "ddim", "eta": 2.0}, r"eta must be in \[0, 1\]"),
    ({"steps": 101}, r"steps must be in \[1, 100\]"),
    ({"sampler": "ula", "levels": (60, 10)}, "ula levels must satisfy"),
    ({"sampler": "ula", "step_scale": -1.0}, "step_scale must be a positive number"),
    ({"generator": None}, "generator must be a torch.Generator"),
    ({"obs": torch.zeros(3, 7)}, "obs has 3 rows but n=4"),
    ({"precision": "fp16"}, "unknown precision 'fp16'"),
])
def test_bad_input_is_one_line(kwargs, match):
    args = {"n": 4, "obs": None, "generator": torch.Generator().manual_seed(0), **kwargs}
    n = args.pop("n")
    with pytest.raises(MotioncompError, match=match) as e:
        sample(Wiggly(1.0), n, **args)
    assert "\n" not in str(e.value)


def test_event_shape_required_when_unknown():
    class Bare:
        schedule = SCHED

        def eps(self, x, t, obs):
            return torch.zeros_like(x)

    with pytest.raises(MotioncompError, match="event_shape is unknown"):
        sample(Bare(), 2, obs=None, generator=torch.Generator())
    x = sample(Bare(), 2, obs=None, generator=torch.Generator().manual_seed(0), event_shape=(3,))
    # ε = 0 everywhere: the ancestral chain shrinks x_T to nearly 0 but adds posterior noise
    assert x.shape == (2, 3) and torch.isfinite(x).all() and not math.isnan(float(x.sum()))


def test_analytic_mixture_score_matches_autograd():
    d = GaussianMixtureDenoiser([[1.0, 2.0], [-2.0, 0.5]], [[[1.0, 0.3], [0.3, 0.5]], 2.0], mix=[0.3, 0.7])
    x = torch.randn(16, 2, dtype=torch.float64, generator=torch.Generator().manual_seed(0), requires_grad=True)
    for t in (0, 40, 99):
        tb = torch.full((16,), t)
        a = float(SCHED.alphas_cumprod[t])
        logp = 0
        comps = []
        for k in range(2):
            mu = torch.tensor(d.means[k]) * math.sqrt(a)
            cov = torch.tensor(d.covs[k]) * a + (1 - a) * torch.eye(2, dtype=torch.float64)
            comps.append(math.log(d.mix[k]) + torch.distributions.MultivariateNormal(mu, cov).log_prob(x))
        logp = torch.logsumexp(torch.stack(comps), 0).sum()
        (grad,) = torch.autograd.grad(logp, x)
        assert torch.allclose(d.score(x.detach(), tb), grad, atol=1e-9)
        assert np.allclose(d.eps(x.detach(), tb).numpy(), -math.sqrt(1 - a) * grad.numpy(), atol=1e-9)


def test_deferred_nan_check_on_accelerators_names_the_first_bad_step():
    from motioncomp.sampling.steps import StepContext

    ctx = StepContext(Wiggly(), None, 2, torch.device("cuda"), "ddpm")  # only the bookkeeping, no CUDA needed
    ctx.record("step 1 (t=99)", torch.ones(2))
    ctx.record("step 2 (t=98)", torch.tensor([1.0, float("inf")]))
    ctx.record("step 3 (t=97)", torch.tensor([float("nan")]))
    with pytest.raises(MotioncompError, match=r"at step 2 \(t=98\)"):
        ctx.check()


@pytest.mark.parametrize("sampler", [pytest.param("ddpm", marks=pytest.mark.slow), "ddim",
                                     pytest.param("ula", marks=pytest.mark.slow)])
def test_bf16_network_precision_stays_close_to_fp32(sampler):
    """bf16 autocast changes the network's arithmetic, not the sampler's: same noise, nearly the same samples."""
    from motioncomp.diffusion.policy import Policy
    from motioncomp.diffusion.representation import Representation
    from motioncomp.model.dit import DiT1D, DiTConfig

    torch.manual_seed(0)
    model = DiT1D(DiTConfig(horizon=16, dof=7, patch=4, hidden=32, depth=2, heads=2))
    with torch.no_grad():
        for p in model.parameters():
            p.add_(0.05 * torch.randn(p.shape))
    rep = Representation(obs_center=(0.0,) * 7)
    policy = Policy(model, Schedule(), rep, {"robot": "fr3"})
    obs = torch.zeros(64, 7)
    kw = {"mcmc_steps": 2} if sampler == "ula" else {}
    run = lambda precision: sample(policy, 64, obs=obs, sampler=sampler, generator=torch.Generator().manual_seed(3),
                                   precision=precision, **kw)  # noqa: E731
    full, half = run("fp32"), run("bf16")
    assert half.dtype == torch.float32 and half.shape == full.shape
    assert not torch.equal(full, half)  # bf16 really ran
    assert (half - full).abs().mean() < 0.02 * full.abs().mean()


class _Boxed(GaussianMixtureDenoiser):
    """A Gaussian at (5, 5) whose samples must stay in the box [-1, 1] x [-2, 0.5] (a joint box stand-in)."""

    def x0_bounds(self, obs):
        lo = torch.tensor([-1.0, -2.0]).expand(obs.shape[0], 2)
        return lo, torch.tensor([1.0, 0.5]).expand(obs.shape[0], 2)


@pytest.mark.parametrize("sampler,options", [("ddpm", {}), ("ddim", {}), ("ula", {"mcmc_steps": 2}),
                                             ("uhmc", {}), ("smc", {})])
def test_samplers_keep_samples_inside_the_denoisers_bounds(sampler, options):
    free = GaussianMixtureDenoiser.gaussian([5.0, 5.0], 1.0, SCHED)
    boxed = _Boxed([[5.0, 5.0]], [1.0], schedule=SCHED)
    obs = torch.zeros(64, 1)
    x_free = sample(free, 64, obs=obs, sampler=sampler, steps=20, generator=torch.Generator().manual_seed(0), **options)
    x_box = sample(boxed, 64, obs=obs, sampler=sampler, steps=20, generator=torch.Generator().manual_seed(0), **options)
    # unbounded, the samples sit near 5, far outside the box (a draw of N(5, 1) falls below 1 with p = 3e-5)
    assert (x_free[:, 0] > 1.0).float().mean() > 0.9
    assert x_box[:, 0].min() >= -1.0 and x_box[:, 0].max() <= 1.0
    assert x_box[:, 1].min() >= -2.0 and x_box[:, 1].max() <= 0.5


def test_x0_at_the_policys_joint_bounds_decodes_strictly_inside_the_limits():
    """float32 bounds from float32 q0, decoded in float64 from float64 q0: rounding alone would cross a limit."""
    from motioncomp.diffusion.policy import Policy
    from motioncomp.diffusion.representation import Representation
    from motioncomp.metrics import joint_limit_violations
    from motioncomp.model.dit import DiT1D, DiTConfig
    from motioncomp.robot.fr3 import joint_limits
    from motioncomp.sampling.rollout import to_trajectory_set

    rep = Representation.for_robot(kind="bspline", horizon=64)
    policy = Policy(DiT1D(DiTConfig(horizon=rep.coeffs, dof=7, patch=4, hidden=32, depth=1, heads=2)), Schedule(),
                    rep, {"robot": "fr3"})
    lower, upper = joint_limits()
    rng = np.random.default_rng(0)
    q0 = lower + (upper - lower) * rng.uniform(0.02, 0.98, (256, 7))
    q0[:64] = np.where(rng.random((64, 7)) < 0.5, lower + 1e-9, upper - 1e-9)  # starts at a limit
    obs = torch.as_tensor(q0, dtype=torch.float32)

    def worst(bounds) -> float:
        q = np.concatenate([to_trajectory_set(b.expand(256, rep.coeffs, 7).clone(), q0, rep, {}).q for b in bounds])
        return joint_limit_violations(q)["worst_rad"]

    assert worst(policy.x0_bounds(obs)) == 0.0  # every state of every path pressed against a bound stays inside
    assert worst(rep.bounds(obs, lower, upper)) > 0.0  # the unshrunk box in float32 does not (what the margin fixes)
