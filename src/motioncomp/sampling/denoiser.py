"""The denoiser protocol that every sampler consumes.

A denoiser is anything with a ``schedule`` (:class:`~motioncomp.diffusion.schedule.Schedule`)
and ``eps(x, t, obs)``:

- ``x``: (B, *event_shape) noisy sample in the model's normalised representation,
- ``t``: (B,) integer diffusion steps in [0, T),
- ``obs``: (B, obs_dim) conditioning (for policies: raw initial joint states q0 in radians),
  or ``None`` for unconditional denoisers such as the 2-D toy,
- returns the predicted noise ε, same shape as ``x``.

Optional attributes the samplers honour:

- ``clip_range: float | None``: clip x0 estimates to [-clip_range, clip_range],
- ``signature: dict``: what composition compares for compatibility (horizon, dof, robot,
  schedule, normalisation); denoisers without one are compatible with anything of equal schedule.
- ``event_shape: tuple[int, ...]``: the shape of one sample, used when the sampler is not told it.

Trained policies, analytic denoisers and compositions all follow it, so compositions nest.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import torch

from motioncomp.diffusion.schedule import Schedule


@runtime_checkable
class Denoiser(Protocol):
    """Predicts the noise ε of ``x`` at step ``t`` given ``obs``."""

    schedule: Schedule

    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """Predicted noise, same shape as ``x``."""
        ...
