"""The training loss: a per-step weighted ε-MSE, and the validation loss at fixed draws."""

from __future__ import annotations

import torch

from motioncomp.diffusion.schedule import Schedule
from motioncomp.runtime.errors import MotioncompError

LOSSES = ("v", "eps", "minsnr", "vclip")
DEFAULT_LOSS = "v"  # of runs that recorded no loss, and of every parameterisation but x0
MIN_SNR_GAMMA = 5.0  # the clip of both minsnr and vclip


def default_loss(parameterisation: str) -> str:
    """The loss new runs of ``parameterisation`` train with: ``vclip`` for ``x0``, else ``v``."""
    return "vclip" if parameterisation == "x0" else DEFAULT_LOSS


def loss_weights(schedule: Schedule, loss: str) -> torch.Tensor:
    """Per-step weights of the ε-MSE: 1 (``eps``), 1/ᾱ_t (``v``), min(SNR_t, 5) / SNR_t (``minsnr``) or
    min(1 + SNR_t, 5) / SNR_t (``vclip``).

    With the ``v`` parameterisation, ||ε_θ - ε||² / ᾱ_t = ||F - v||²: every noise level counts
    alike in v-space, where plain ε-MSE down-weights the noisy levels by ᾱ_t (why that matters:
    docs/measurements.md). ``minsnr`` (Hang et al. 2023) is the x0-MSE weighted by
    min(SNR_t, 5), SNR_t = ᾱ_t / (1 - ᾱ_t): the ε error of an x0 estimate is its x0 error times
    sqrt(SNR_t), so the noisiest levels count by their SNR and the clean ones no more than 5x.
    ``vclip`` is the v-MSE's weighting of the x0 error, 1 + SNR_t, clipped at 5: the noisiest levels,
    where a mixture's mode is chosen, keep the weight 1 that ``minsnr`` takes from them.
    """
    if loss not in LOSSES:
        raise MotioncompError(f"unknown loss '{loss}' (valid: {', '.join(LOSSES)})")
    ab = schedule.alphas_cumprod
    snr = ab / (1 - ab)
    if loss in ("minsnr", "vclip"):
        x0_weight = (snr if loss == "minsnr" else 1 + snr).clamp(max=MIN_SNR_GAMMA)
        return (x0_weight / snr).float()
    return (1.0 / ab if loss == "v" else torch.ones_like(ab)).float()


def weighted_mse(pred: torch.Tensor, target: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    """mean over the batch of w_b * mean((pred_b - target_b)^2)."""
    return (w * (pred - target).square().mean(dim=(1, 2))).mean()


@torch.no_grad()
def validation_loss(model: torch.nn.Module, schedule: Schedule, x: torch.Tensor, cond: torch.Tensor,
                    weights: torch.Tensor, seed: int = 1234, repeats: int = 4) -> float:
    """The training loss on (x, cond) at fixed draws of t and noise (the same every call, so curves are comparable)."""
    g = torch.Generator().manual_seed(seed)
    x, cond = x.repeat(repeats, 1, 1), cond.repeat(repeats, 1)
    t = torch.randint(0, schedule.T, (x.shape[0],), generator=g).to(x.device)
    noise = torch.randn(x.shape, generator=g).to(x.device)
    was_training = model.training
    model.eval()
    loss = weighted_mse(model(schedule.add_noise(x, noise, t), t, cond), noise, weights[t]).item()
    model.train(was_training)
    return loss
