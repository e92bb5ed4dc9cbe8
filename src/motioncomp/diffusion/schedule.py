"""The variance-preserving noise schedule, computed as ``diffusers`` computes it and exposed as plain tensors.

Forward process: x_t = sqrt(ᾱ_t) x0 + sqrt(1 - ᾱ_t) ε, for t = 0 … T-1 (diffusers' indexing:
t = 0 is the least noisy level). Conversions between the ε-prediction, the x0 estimate and the
score ∇ log p_t(x) = -ε / sqrt(1 - ᾱ_t) live here, so every sampler uses the same formulas.

β_t and ᾱ_t are diffusers' ``DDPMScheduler`` formulas, in its float32 and order of operations, so
they equal its tensors bit for bit (tests/test_model.py); diffusers itself, whose import pulls in
``torch._dynamo`` (seconds), is imported only by :meth:`Schedule.diffusers_scheduler`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import torch

from motioncomp.runtime.errors import MotioncompError

BETA_SCHEDULES = ("squaredcos_cap_v2", "linear", "scaled_linear")


@dataclass(frozen=True)
class ScheduleConfig:
    """Everything that defines the schedule; stored in checkpoints and compared on composition."""

    num_train_timesteps: int = 100
    beta_schedule: str = "squaredcos_cap_v2"
    beta_start: float = 1e-4  # used by the linear schedules only
    beta_end: float = 0.02

    def to_dict(self) -> dict:
        """Plain-dict form for ``config.json``."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "ScheduleConfig":
        """Inverse of :meth:`to_dict`; unknown keys are an error."""
        try:
            return cls(**d)
        except TypeError as e:
            raise MotioncompError(f"invalid schedule config {d}: {e}") from None


def _cosine_alpha_bar(t: float) -> float:
    return math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2


def diffusers_betas(config: ScheduleConfig) -> torch.Tensor:
    """β_0 … β_{T-1} in float32, as ``DDPMScheduler(**config)`` computes them (``betas_for_alpha_bar`` for the cosine)."""
    T = config.num_train_timesteps
    if config.beta_schedule == "linear":
        return torch.linspace(config.beta_start, config.beta_end, T, dtype=torch.float32)
    if config.beta_schedule == "scaled_linear":
        return torch.linspace(config.beta_start**0.5, config.beta_end**0.5, T, dtype=torch.float32) ** 2
    if config.beta_schedule != "squaredcos_cap_v2":
        raise MotioncompError(f"unknown beta schedule '{config.beta_schedule}' (valid: {', '.join(BETA_SCHEDULES)})")
    betas = [min(1 - _cosine_alpha_bar((i + 1) / T) / _cosine_alpha_bar(i / T), 0.999) for i in range(T)]
    return torch.tensor(betas, dtype=torch.float32)


class Schedule:
    """ᾱ_t, β_t and the ε ↔ x0 ↔ score conversions for one :class:`ScheduleConfig`."""

    def __init__(self, config: ScheduleConfig = ScheduleConfig()):
        if config.beta_schedule not in BETA_SCHEDULES:
            raise MotioncompError(f"unknown beta schedule '{config.beta_schedule}' (valid: {', '.join(BETA_SCHEDULES)})")
        if config.num_train_timesteps < 2:
            raise MotioncompError(f"num_train_timesteps must be >= 2, got {config.num_train_timesteps}")
        self.config = config
        betas32 = diffusers_betas(config)
        self.betas: torch.Tensor = betas32.to(torch.float64)
        self.alphas: torch.Tensor = 1.0 - self.betas
        self.alphas_cumprod: torch.Tensor = torch.cumprod(1.0 - betas32, dim=0).to(torch.float64)

    @property
    def T(self) -> int:
        """Number of diffusion steps."""
        return self.config.num_train_timesteps

    def diffusers_scheduler(self, cls: type | None = None, **overrides) -> object:
        """A fresh diffusers scheduler (``cls``: ``DDPMScheduler`` by default, ``DDIMScheduler``, ...) on this schedule."""
        if cls is None:
            from diffusers import DDPMScheduler

            cls = DDPMScheduler
        c = self.config
        kwargs = dict(
            num_train_timesteps=c.num_train_timesteps,
            beta_schedule=c.beta_schedule,
            beta_start=c.beta_start,
            beta_end=c.beta_end,
            prediction_type="epsilon",
        )
        kwargs.update(overrides)
        return cls(**kwargs)

    def _coef(self, values: torch.Tensor, t: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
        """values[t] reshaped to broadcast against ``like`` (batch dim first)."""
        t = torch.as_tensor(t, device=values.device).long()
        v = values[t].to(device=like.device, dtype=like.dtype)
        if v.ndim == 0:
            return v
        return v.reshape(v.shape + (1,) * (like.ndim - v.ndim))

    def add_noise(self, x0: torch.Tensor, eps: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """x_t = sqrt(ᾱ_t) x0 + sqrt(1 - ᾱ_t) ε."""
        a = self._coef(self.alphas_cumprod, t, x0)
        return a.sqrt() * x0 + (1 - a).sqrt() * eps

    def eps_to_x0(self, x_t: torch.Tensor, eps: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """x0 = (x_t - sqrt(1 - ᾱ_t) ε) / sqrt(ᾱ_t)."""
        a = self._coef(self.alphas_cumprod, t, x_t)
        return (x_t - (1 - a).sqrt() * eps) / a.sqrt()

    def x0_to_eps(self, x_t: torch.Tensor, x0: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """ε = (x_t - sqrt(ᾱ_t) x0) / sqrt(1 - ᾱ_t)."""
        a = self._coef(self.alphas_cumprod, t, x_t)
        return (x_t - a.sqrt() * x0) / (1 - a).sqrt()

    def eps_to_score(self, eps: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """score = -ε / sqrt(1 - ᾱ_t)."""
        a = self._coef(self.alphas_cumprod, t, eps)
        return -eps / (1 - a).sqrt()

    def score_to_eps(self, score: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """ε = -sqrt(1 - ᾱ_t) score."""
        a = self._coef(self.alphas_cumprod, t, score)
        return -score * (1 - a).sqrt()

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Schedule) and other.config == self.config

    def __hash__(self) -> int:
        return hash(self.config)

    def __repr__(self) -> str:
        return f"Schedule({self.config})"
