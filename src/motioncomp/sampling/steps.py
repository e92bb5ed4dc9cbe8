"""Building blocks shared by the samplers: timestep grids, noise drawing, the clipped x0 estimate, the
ancestral (DDPM) step, the NaN guard.

Every coefficient comes from the denoiser's :class:`~motioncomp.diffusion.schedule.Schedule`
(float64, converted once to Python floats per step so the inner loop does no indexing or host
syncs). All noise is drawn on the CPU from one ``torch.Generator`` and then moved to the device,
so a seed gives the same noise on CPU and GPU.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from motioncomp.diffusion.schedule import Schedule
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.precision_names import PRECISIONS
from motioncomp.sampling.denoiser import denoiser_info


def trailing_timesteps(T: int, steps: int) -> list[int]:
    """``steps`` timesteps from T-1 down, spaced like diffusers' ``timestep_spacing="trailing"``."""
    if not 1 <= steps <= T:
        raise MotioncompError(f"steps must be in [1, {T}] for a schedule with T={T}, got {steps}")
    ratio = T / steps
    return [int(t) for t in np.round(np.arange(T, 0, -ratio)).astype(np.int64) - 1]


def alpha_bar(schedule: Schedule, t: int) -> float:
    """ᾱ_t as a Python float, with ᾱ_{-1} = 1 (the clean data)."""
    return 1.0 if t < 0 else float(schedule.alphas_cumprod[t])


class NoiseSource:
    """Standard normal noise from a CPU generator, moved to ``device`` in ``dtype``."""

    def __init__(self, generator: torch.Generator, device: torch.device, dtype: torch.dtype = torch.float32):
        if not isinstance(generator, torch.Generator):
            raise MotioncompError(f"generator must be a torch.Generator, got {type(generator).__name__}")
        if generator.device.type != "cpu":
            raise MotioncompError("generator must be a CPU torch.Generator (noise is drawn on the CPU, then moved)")
        self.generator, self.device, self.dtype = generator, torch.device(device), dtype

    def __call__(self, shape: tuple[int, ...]) -> torch.Tensor:
        z = torch.randn(shape, generator=self.generator, dtype=self.dtype)
        return z if self.device.type == "cpu" else z.to(self.device, non_blocking=True)




def check_precision(precision: str) -> None:
    """One-line error for an unknown network precision."""
    if precision not in PRECISIONS:
        raise MotioncompError(f"unknown precision '{precision}' (valid: {', '.join(PRECISIONS)})")


def clamp_to(x: torch.Tensor, bounds: tuple[torch.Tensor, torch.Tensor] | None) -> torch.Tensor:
    """``x`` clamped elementwise into ``bounds`` = (lo, hi), broadcast against x; ``x`` itself when None."""
    if bounds is None:
        return x
    return torch.minimum(torch.maximum(x, bounds[0]), bounds[1])


class StepContext:
    """Per-run state: the denoiser, obs, one batched ``t`` tensor per level, the clip range, the NaN guard.

    ``precision="bf16"`` evaluates the denoiser under ``torch.autocast`` in bfloat16 (matmuls and
    attention in bf16, normalisations in fp32) and returns ε as float32; the sampler's own
    arithmetic stays in float32 either way (speed and effect on samples: ``motioncomp bench``).
    """

    def __init__(self, denoiser, obs: torch.Tensor | None, n: int, device: torch.device, sampler: str,
                 precision: str = "fp32"):
        check_precision(precision)
        self.denoiser, self.obs, self.sampler, self.precision = denoiser, obs, sampler, precision
        self.schedule: Schedule = denoiser.schedule
        self.n, self.device = n, device
        info = denoiser_info(denoiser)
        self.clip = None if info.clip_range is None else float(info.clip_range)
        self.bounds = None if info.x0_bounds is None or obs is None else info.x0_bounds(obs)
        self.pin = info.pin  # an EndPin (motioncomp.sampling.pin) or None
        # The last step's ε is divided by the composition's weight sum (see denoiser.py); None: unchanged.
        self.final_scale = None if info.weight_sum <= 0 or info.weight_sum == 1.0 else 1.0 / info.weight_sum
        self._t_cache: dict[int, torch.Tensor] = {}
        self._flags: list[torch.Tensor] = []
        self._labels: list[str] = []
        self.evals = 0  # ε-evaluations of the denoiser per sample so far (batched calls count once)

    def t_batch(self, t: int) -> torch.Tensor:
        """(n,) long tensor filled with ``t`` on the device (cached)."""
        tb = self._t_cache.get(t)
        if tb is None:
            tb = self._t_cache[t] = torch.full((self.n,), t, dtype=torch.long, device=self.device)
        return tb

    def eps(self, x: torch.Tensor, t: int) -> torch.Tensor:
        """The denoiser's ε at level ``t`` (float32; computed in bf16 under ``precision="bf16"``)."""
        self.evals += 1
        if self.precision == "fp32":
            return self.denoiser.eps(x, self.t_batch(t), self.obs)
        with torch.autocast(self.device.type, dtype=torch.bfloat16):
            eps = self.denoiser.eps(x, self.t_batch(t), self.obs)
        return eps.float()

    def x0(self, x: torch.Tensor, eps: torch.Tensor, t: int, final: bool = False) -> torch.Tensor:
        """x0 estimate from ε, clipped to the denoiser's ``clip_range`` and clamped to its ``x0_bounds``.

        ``final`` marks the sampler's last step, where a composition's ε is divided by its weight sum.
        """
        if final and self.final_scale is not None:
            eps = eps * self.final_scale
        a = alpha_bar(self.schedule, t)
        x0 = (x - math.sqrt(1.0 - a) * eps) / math.sqrt(a)
        return self.project(x0 if self.clip is None else x0.clamp(-self.clip, self.clip))

    def project(self, x: torch.Tensor) -> torch.Tensor:
        """``x`` clamped elementwise into the denoiser's ``x0_bounds`` (unchanged when it has none), its pinned rows
        set to the pin's goal (:mod:`motioncomp.sampling.pin`) when it has one."""
        x = clamp_to(x, self.bounds)
        return x if self.pin is None else self.pin.apply(x)

    def hold(self, new: torch.Tensor, old: torch.Tensor) -> torch.Tensor:
        """An MCMC move's ``new`` x_t with the pinned rows kept from ``old`` (``new`` itself without a pin)."""
        return new if self.pin is None else self.pin.hold(new, old)

    def record(self, label: str, *tensors: torch.Tensor) -> None:
        """Check that ``tensors`` are finite after step ``label``: at once on the CPU; on an accelerator the
        flag stays on the device (no host sync per step) until :meth:`check`."""
        s = tensors[0].sum()
        for extra in tensors[1:]:
            s = s + extra.sum()
        finite = torch.isfinite(s)
        if self.device.type == "cpu":
            if not bool(finite):
                self._fail(label)
            return
        self._flags.append(finite)
        self._labels.append(label)

    def check(self) -> None:
        """Raise a :class:`MotioncompError` naming the first step that produced NaN or inf."""
        if not self._flags:
            return
        ok = torch.stack(self._flags)
        if not bool(ok.all()):
            self._fail(self._labels[int((~ok).nonzero()[0, 0])])

    def _fail(self, label: str) -> None:
        raise MotioncompError(
            f"{self.sampler} sampling produced NaN/inf at {label} "
            f"(check the denoiser's weights, the weights of the composition and the step size)"
        )


def grid(ctx: StepContext, steps: int | None) -> list[tuple[int, int]]:
    """(t, next t) pairs of the trailing grid of ``steps`` levels (default: all T); the last next t is -1."""
    ts = trailing_timesteps(ctx.schedule.T, ctx.schedule.T if steps is None else int(steps))
    return list(zip(ts, ts[1:] + [-1]))


def ddpm_coefficients(schedule: Schedule, t: int, prev: int) -> tuple[float, float, float]:
    """(c_x0, c_xt, std) of the ancestral step t -> prev: x_prev = c_x0·x0 + c_xt·x_t + std·z."""
    a_t, a_p = alpha_bar(schedule, t), alpha_bar(schedule, prev)
    alpha = a_t / a_p
    beta = 1.0 - alpha
    c_x0 = math.sqrt(a_p) * beta / (1.0 - a_t)
    c_xt = math.sqrt(alpha) * (1.0 - a_p) / (1.0 - a_t)
    var = max((1.0 - a_p) / (1.0 - a_t) * beta, 1e-20)
    return c_x0, c_xt, (math.sqrt(var) if prev >= 0 else 0.0)


def ddpm_step_from_eps(ctx: StepContext, x: torch.Tensor, eps: torch.Tensor, t: int, prev: int,
                       noise: NoiseSource) -> torch.Tensor:
    """The ancestral step t -> prev given ``eps``, the denoiser's ε at (x, t) already evaluated."""
    c_x0, c_xt, std = ddpm_coefficients(ctx.schedule, t, prev)
    out = c_x0 * ctx.x0(x, eps, t, final=prev < 0) + c_xt * x
    if std > 0:
        out = out + std * noise(x.shape)
    return out


def inv_sigma(schedule: Schedule, t: int) -> float:
    """1 / sqrt(1 - ᾱ_t): the factor that turns -ε into the score at level ``t``."""
    return 1.0 / math.sqrt(1.0 - alpha_bar(schedule, t))


def check_generator_and_n(n: int) -> None:
    """One-line error for a non-positive sample count."""
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n <= 0:
        raise MotioncompError(f"n must be a positive integer, got {n!r}")
