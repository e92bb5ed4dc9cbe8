"""DiT-1D, presets, representation and schedule parity with diffusers."""

import numpy as np
import pytest
import torch
from torch.utils.flop_counter import FlopCounterMode

from motioncomp.diffusion.representation import DEFAULT_CLIP, DEFAULT_SCALE, Representation
from motioncomp.diffusion.schedule import BETA_SCHEDULES, Schedule, ScheduleConfig
from motioncomp.model.dit import DiT1D, DiTConfig, sincos_1d
from motioncomp.model.presets import MODEL_PRESETS, get_model_preset
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.precision_names import PRECISION_CHOICES

CFG = DiTConfig(horizon=16, dof=7, cond_dim=7, patch=4, hidden=32, depth=2, heads=2)


def _randomise(model: torch.nn.Module, seed: int = 0) -> torch.nn.Module:
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in model.parameters():
            p.copy_(0.1 * torch.randn(p.shape, generator=g))
    return model


def _inputs(B=5, seed=1):
    g = torch.Generator().manual_seed(seed)
    return torch.randn(B, 16, 7, generator=g), torch.randint(0, 100, (B,), generator=g), torch.randn(B, 7, generator=g)


def test_shapes_and_zero_output_at_init():
    model = DiT1D(CFG)
    x, t, c = _inputs()
    out = model(x, t, c)
    assert out.shape == (5, 16, 7)
    assert torch.equal(out, torch.zeros_like(out))


def test_output_depends_on_x_t_and_cond():
    model = _randomise(DiT1D(CFG))
    x, t, c = _inputs()
    base = model(x, t, c)
    assert base.abs().mean() > 1e-3
    assert not torch.allclose(base, model(x + 1.0, t, c))
    assert not torch.allclose(base, model(x, (t + 37) % 100, c))
    assert not torch.allclose(base, model(x, t, c + 1.0))
    # samples do not interact: changing one batch row leaves the others unchanged
    x2 = x.clone()
    x2[0] += 1.0
    assert torch.allclose(model(x2, t, c)[1:], base[1:], atol=1e-6)


def test_sincos_embedding():
    pe = sincos_1d(8, 5)
    assert pe.shape == (5, 8)
    np.testing.assert_allclose(pe[0], [0, 0, 0, 0, 1, 1, 1, 1])
    np.testing.assert_allclose(pe[3, 0], np.sin(3.0))
    assert not DiT1D(CFG).pos_embed.requires_grad


def test_flop_count_matches_torch_counter():
    model = _randomise(DiT1D(CFG))
    x, t, c = _inputs(B=4)
    with FlopCounterMode(display=False) as counter:
        model(x, t, c)
    counted = counter.get_total_flops() / 4
    assert abs(model.flops_per_sample() - counted) / counted < 0.05


def test_config_validation():
    with pytest.raises(MotioncompError, match="multiple of patch"):
        DiTConfig(horizon=10, patch=4)
    with pytest.raises(MotioncompError, match="heads"):
        DiTConfig(hidden=30, heads=4)
    with pytest.raises(MotioncompError, match="invalid model config"):
        DiTConfig.from_dict({"horizon": 16, "bogus": 1})
    assert DiTConfig.from_dict(CFG.to_dict()) == CFG


def test_presets():
    from motioncomp.diffusion.train_presets import TRAIN_PRESETS, get_train_preset

    paper = get_model_preset("paper")
    assert (paper.depth, paper.hidden, paper.heads, paper.patch) == (12, 384, 6, 2)
    assert set(MODEL_PRESETS) >= {"paper", "cpu", "tiny"}
    for p in MODEL_PRESETS.values():
        m = p.model_config(64, 7)
        assert m.horizon == 64 and m.tokens == 64 // p.patch
    with pytest.raises(MotioncompError, match="valid: paper, cpu, tiny"):
        get_model_preset("huge")
    # every training preset trains the architecture of the same name
    assert set(TRAIN_PRESETS) == set(MODEL_PRESETS)
    assert all(t.model is MODEL_PRESETS[name] and t.steps > 0 for name, t in TRAIN_PRESETS.items())
    assert (get_train_preset("cpu").steps, get_train_preset("cpu").batch_size) == (1500, 128)
    with pytest.raises(MotioncompError, match="unknown preset 'huge'"):
        get_train_preset("huge")


def test_defaults_agree():
    from motioncomp.diffusion.eps_model import DEFAULT_PARAMETERISATION, LEGACY_PARAMETERISATION, EpsModel
    from motioncomp.diffusion.losses import DEFAULT_LOSS
    from motioncomp.diffusion.train_config import TrainConfig

    net = DiT1D(DiTConfig(horizon=16, patch=8, hidden=32, depth=1, heads=2))
    assert EpsModel(net, Schedule()).parameterisation == TrainConfig().parameterisation == DEFAULT_PARAMETERISATION
    assert DEFAULT_PARAMETERISATION == "x0" and TrainConfig().resolved().loss == "vclip"
    assert TrainConfig(parameterisation="v").resolved().loss == DEFAULT_LOSS == "v"  # as before x0 was the default
    assert TrainConfig(loss="eps").resolved().loss == "eps"
    assert LEGACY_PARAMETERISATION == "direct"  # what a config.json without the field was trained with
    import inspect
    import typing

    from motioncomp.cli.policy import sample, train
    from motioncomp.diffusion.eps_model import PARAMETERISATIONS
    from motioncomp.diffusion.representation import DEFAULT_KIND
    from motioncomp.diffusion.train_presets import TRAIN_PRESETS

    # the CLI reads its defaults from the torch-free diffusion.defaults, as the library does
    cli = inspect.signature(train).parameters
    assert cli["parameterisation"].default == DEFAULT_PARAMETERISATION and cli["representation"].default == DEFAULT_KIND
    assert cli["preset"].default == TrainConfig().preset and TrainConfig().representation == DEFAULT_KIND
    hints = typing.get_type_hints(train)
    assert set(typing.get_args(hints["parameterisation"])) == set(PARAMETERISATIONS)
    assert set(typing.get_args(hints["preset"])) == set(TRAIN_PRESETS)
    assert typing.get_args(typing.get_type_hints(sample)["precision"]) == PRECISION_CHOICES


def test_representation_round_trip_and_fixed_normalisation():
    from motioncomp.robot.fr3 import home_qpos

    rep = Representation.for_robot()
    assert rep.scale == DEFAULT_SCALE and rep.clip_range == DEFAULT_CLIP
    rng = np.random.default_rng(0)
    q = home_qpos() + 0.3 * rng.standard_normal((4, 9, 7))
    x = rep.encode(q)
    assert x.shape == (4, 8, 7)
    np.testing.assert_allclose(x * rep.scale, q[:, 1:] - q[:, :1])
    np.testing.assert_allclose(rep.decode(x, q[:, 0]), q, atol=1e-12)
    xt = rep.encode(torch.from_numpy(q))
    assert torch.allclose(rep.decode(xt, q[:, 0]), torch.from_numpy(q))
    np.testing.assert_allclose(rep.normalise_obs(home_qpos()), 0.0)
    np.testing.assert_allclose(rep.normalise_obs(home_qpos() + 0.5), 0.5 / rep.obs_scale)
    assert Representation.from_dict(rep.to_dict()) == rep
    with pytest.raises(MotioncompError):
        rep.encode(q[..., :6])
    with pytest.raises(MotioncompError):
        Representation.from_dict({"kind": "delta_q"})


@pytest.mark.parametrize("beta_schedule", BETA_SCHEDULES)
@pytest.mark.parametrize("T", [2, 10, 100, 1000])
def test_schedule_is_diffusers_bit_for_bit(beta_schedule, T):
    """The schedule computes β and ᾱ itself (no diffusers import); they must be diffusers' float32 tensors exactly."""
    from diffusers import DDPMScheduler

    config = ScheduleConfig(num_train_timesteps=T, beta_schedule=beta_schedule, beta_start=1e-4, beta_end=0.02)
    s = Schedule(config)
    ref = DDPMScheduler(num_train_timesteps=T, beta_schedule=beta_schedule, beta_start=1e-4, beta_end=0.02)
    assert torch.equal(s.betas, ref.betas.double())
    assert torch.equal(s.alphas, 1.0 - ref.betas.double())
    assert torch.equal(s.alphas_cumprod, ref.alphas_cumprod.double())
    assert isinstance(s.diffusers_scheduler(), DDPMScheduler)


def test_the_default_cosine_schedule_ends_near_pure_noise():
    s = Schedule()
    # the pitfall the representation's clip range answers
    assert s.alphas_cumprod[-1] < 1e-6 and s.betas[-1] > 0.99


def _tiny_policy():
    from motioncomp.diffusion.policy import Policy

    model = _randomise(DiT1D(CFG), seed=3)
    with torch.no_grad():  # keep ε moderate so the chain stays numerically tame
        model.final_layer.linear.weight.mul_(0.1)
    return Policy(model, Schedule(), Representation.for_robot(), {"robot": "franka_fr3"})


def test_ddpm_chain_matches_diffusers_scheduler():
    """samplers.sample with a Policy = diffusers' DDPMScheduler loop with clip_sample at the policy's range."""
    from diffusers import DDPMScheduler

    from motioncomp.sampling.samplers import sample

    policy = _tiny_policy()
    policy.x0_bounds = None  # the joint-box clamp is ours, not diffusers' (tested in test_samplers)
    obs = torch.from_numpy(np.tile(Representation.for_robot().obs_center, (3, 1))).float()
    ours = sample(policy, 3, obs=obs, sampler="ddpm", generator=torch.Generator().manual_seed(5))
    sched = policy.schedule.diffusers_scheduler(DDPMScheduler, clip_sample=True, clip_sample_range=policy.clip_range)
    g = torch.Generator().manual_seed(5)
    x = torch.randn((3, 16, 7), generator=g)
    for t in sched.timesteps:
        eps = policy.eps(x, torch.full((3,), int(t)), obs)
        x = sched.step(eps, t, x, generator=g).prev_sample
    torch.testing.assert_close(ours, x, rtol=1e-4, atol=1e-4)
    assert ours.abs().max() <= policy.clip_range + 1e-6


def test_ddim_matches_diffusers_trailing():
    from diffusers import DDIMScheduler

    from motioncomp.sampling.samplers import sample

    policy = _tiny_policy()
    policy.x0_bounds = None  # the joint-box clamp is ours, not diffusers'
    obs = torch.from_numpy(np.tile(Representation.for_robot().obs_center, (3, 1))).float()
    ours = sample(policy, 3, obs=obs, sampler="ddim", steps=10, generator=torch.Generator().manual_seed(6))
    sched = policy.schedule.diffusers_scheduler(DDIMScheduler, clip_sample=True, clip_sample_range=policy.clip_range,
                                                timestep_spacing="trailing")
    sched.set_timesteps(10)
    x = torch.randn((3, 16, 7), generator=torch.Generator().manual_seed(6))
    for t in sched.timesteps:
        x = sched.step(policy.eps(x, torch.full((3,), int(t)), obs), t, x, eta=0.0).prev_sample
    torch.testing.assert_close(ours, x, rtol=1e-4, atol=1e-4)


class _Oracle(torch.nn.Module):
    """Stands in for the DiT: returns a fixed tensor whatever the input."""

    def __init__(self, out):
        super().__init__()
        self.out, self.config = out, CFG

    def forward(self, x, t, cond):
        return self.out


def test_eps_model_parameterisations():
    from motioncomp.diffusion.eps_model import EpsModel

    s = Schedule()
    g = torch.Generator().manual_seed(2)
    x0, eps = torch.randn(4, 16, 7, generator=g), torch.randn(4, 16, 7, generator=g)
    t = torch.tensor([0, 10, 60, 99])
    xt = s.add_noise(x0, eps, t)
    a = s.alphas_cumprod[t].sqrt().float()[:, None, None]
    sig = (1 - s.alphas_cumprod[t]).sqrt().float()[:, None, None]
    v = a * eps - sig * x0
    # a net that predicts v exactly yields the exact ε, and x0 = α x_t - σ F
    torch.testing.assert_close(EpsModel(_Oracle(v), s, "v")(xt, t, None), eps, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(EpsModel(_Oracle(eps), s, "direct")(xt, t, None), eps)
    # a net that predicts x0 exactly yields the exact ε, and the sampler's x0 estimate is F itself
    x0_model = EpsModel(_Oracle(x0.double()), s, "x0").double()
    eps_hat = x0_model(xt.double(), t, None)
    torch.testing.assert_close(eps_hat, eps.double(), atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(s.eps_to_x0(xt.double(), eps_hat, t), x0.double(), atol=1e-5, rtol=1e-5)
    # a fresh DiT outputs 0, so the v-model's ε is σ_t x_t, whose x0 estimate is bounded at t = T-1
    fresh = EpsModel(DiT1D(CFG), s, "v")
    x, tt, c = _inputs()
    torch.testing.assert_close(fresh(x, tt, c), (1 - s.alphas_cumprod[tt]).sqrt().float()[:, None, None] * x)
    tt = torch.full((5,), 99)
    x0_hat = s.eps_to_x0(x.double(), fresh(x, tt, c).double(), tt)
    assert x0_hat.abs().max() < 0.01
    # so does the x0-model's (F = 0 is the x0 estimate): ε = x_t / σ_t, the exact ε of data at x0 = 0
    sig = (1 - s.alphas_cumprod[tt]).sqrt().float()[:, None, None]
    torch.testing.assert_close(EpsModel(DiT1D(CFG), s, "x0")(x, tt, c), x / sig)
    with pytest.raises(MotioncompError, match="parameterisation"):
        EpsModel(DiT1D(CFG), s, "x1")


@pytest.mark.parametrize("loss", ["minsnr", "vclip"])
def test_clipped_losses_are_the_x0_error_weighted_by_a_clipped_snr(loss):
    from motioncomp.diffusion.eps_model import EpsModel
    from motioncomp.diffusion.losses import MIN_SNR_GAMMA, loss_weights, weighted_mse

    s = Schedule()
    g = torch.Generator().manual_seed(3)
    x0, eps, f = (torch.randn(100, 16, 7, generator=g, dtype=torch.float64) for _ in range(3))
    t = torch.arange(100)
    xt = s.add_noise(x0, eps, t)
    eps_hat = EpsModel(_Oracle(f), s, "x0").double()(xt, t, None)
    snr = s.alphas_cumprod / (1 - s.alphas_cumprod)
    x0_weight = (snr if loss == "minsnr" else 1 + snr).clamp(max=MIN_SNR_GAMMA)  # vclip: the v-MSE's 1 + SNR, clipped
    per_step = (f - x0).square().mean(dim=(1, 2)) * x0_weight
    w = loss_weights(s, loss).double()
    torch.testing.assert_close(weighted_mse(eps_hat, eps, w), per_step.mean(), rtol=1e-4, atol=0)
    assert w[0] < w[-1]  # in ε terms the clean levels count 5 / SNR
    # the noisiest level: minsnr weighs its x0 error by its SNR (~0), vclip by 1, as the v-MSE does
    assert float(x0_weight[-1]) == pytest.approx(float(snr[-1] if loss == "minsnr" else 1 + snr[-1]))
    assert float((loss_weights(s, "v").double() * snr)[-1]) == pytest.approx(float(1 + snr[-1]), rel=1e-5)


def test_activation_is_configurable_and_legacy_configs_load_as_gelu_tanh():
    assert DiTConfig().activation == "gelu"
    model = DiT1D(CFG)
    assert model.blocks[0].mlp[1].approximate == "none"
    legacy = {k: v for k, v in CFG.to_dict().items() if k != "activation"}  # written before the field existed
    old = DiT1D(DiTConfig.from_dict(legacy))
    assert old.config.activation == "gelu_tanh" and old.blocks[0].mlp[1].approximate == "tanh"
    assert DiTConfig.from_dict(CFG.to_dict()) == CFG
    with pytest.raises(MotioncompError, match="unknown activation 'relu'"):
        DiTConfig(activation="relu")
