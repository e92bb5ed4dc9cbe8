"""The denoiser protocol that every sampler and composition consumes, and the defaults of its optional parts.

Required: ``schedule`` (:class:`~motioncomp.diffusion.schedule.Schedule`) and ``eps(x, t, obs)``:

- ``x``: (B, *event_shape) noisy sample in the model's normalised representation,
- ``t``: (B,) integer diffusion steps in [0, T),
- ``obs``: (B, obs_dim) conditioning (for policies: raw initial joint states q0 in radians),
  or ``None`` for unconditional denoisers such as the 2-D toy,
- returns the predicted noise ε, same shape as ``x``.

Optional attributes (read only through :func:`denoiser_info`, which fills in the defaults):

- ``clip_range: float | None`` (default None): samplers clip x0 estimates to [-clip_range, clip_range];
- ``x0_bounds(obs) -> (lo, hi) | None`` (default None): elementwise bounds, broadcastable to x, that
  samplers clamp every x0 estimate and the returned sample to (for policies: the robot's joint box
  in the model's units, so no sample leaves the joint limits);
- ``signature: dict | None`` (default None): what composition compares for compatibility
  (horizon, dof, robot, schedule, representation); without one, anything of equal schedule fits;
- ``event_shape: tuple[int, ...] | None`` (default None): the shape of one sample, used when the
  sampler is not told it;
- ``device: torch.device | str | None`` (default None, meaning CPU): where ``eps`` wants its inputs;
- ``positive_weight_sum: float`` (default 1.0): Σ of the positive weights behind this density
  (1 for one expert); bounds its curvature for the ULA step-size cap;
- ``weight_sum: float`` (default 1.0): Σ of all the weights behind this density (1 for one expert).
  The last step of every sampler divides the composed ε by it (when it is positive) before taking
  the x0 estimate: in directions where every expert's data has no spread (the noise directions of
  smooth trajectories), each expert's ε is the noise itself and the weighted sum counts it
  ``weight_sum`` times (docs/samplers.md, "the last step of a composition");
- ``pin: EndPin | None`` (default None): the last rows fixed to per-sample goals at every level
  (:mod:`motioncomp.sampling.pin`).

Optional group evaluation (read only through :func:`batch_support`): a denoiser may offer

- ``batch_key() -> Hashable | None``: experts with equal keys (and of the same class) can be
  evaluated together; None means "not batchable";
- a class-level ``eps_group(experts, weights, batching) -> ExpertGroup`` that builds the
  evaluator for such experts (``batching``: ``"auto"``, ``"vmap"`` or ``"models"``).

Trained policies, analytic denoisers and compositions all follow the protocol, so compositions nest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Hashable, Protocol, Sequence, runtime_checkable

import torch

from motioncomp.diffusion.schedule import Schedule


@runtime_checkable
class Denoiser(Protocol):
    """Predicts the noise ε of ``x`` at step ``t`` given ``obs`` (see the module docstring)."""

    schedule: Schedule

    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """Predicted noise, same shape as ``x``."""
        ...


class ExpertGroup(Protocol):
    """Experts evaluated together: ``weighted_eps`` returns Σ_i w_i ε_i(x, t, obs) over ``experts``."""

    kind: str  # how they are evaluated, e.g. "loop", "models", "vmap"
    experts: list
    weights: list[float]

    def weighted_eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """Σ_i w_i ε_i(x, t, obs) over this group."""
        ...

    def expert_eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> list[torch.Tensor]:
        """Each expert's own (unweighted) ε(x, t, obs), in the order of ``experts`` (optional: see
        :meth:`~motioncomp.sampling.composition.Composition.expert_eps`)."""
        ...


GroupFactory = Callable[[Sequence, Sequence[float], str], ExpertGroup]


@dataclass(frozen=True)
class DenoiserInfo:
    """A denoiser's optional attributes with their defaults filled in (see the module docstring)."""

    schedule: Schedule
    clip_range: float | None = None
    x0_bounds: Callable | None = None
    signature: dict | None = None
    event_shape: tuple[int, ...] | None = None
    device: torch.device | str | None = None
    positive_weight_sum: float = 1.0
    weight_sum: float = 1.0
    pin: object | None = None


def denoiser_info(d) -> DenoiserInfo:
    """The optional attributes of ``d`` (a :class:`Denoiser`), or their defaults where ``d`` lacks them."""
    return DenoiserInfo(
        schedule=d.schedule,
        clip_range=getattr(d, "clip_range", None),
        x0_bounds=getattr(d, "x0_bounds", None),
        signature=getattr(d, "signature", None),
        event_shape=getattr(d, "event_shape", None),
        device=getattr(d, "device", None),
        positive_weight_sum=float(getattr(d, "positive_weight_sum", 1.0)),
        weight_sum=float(getattr(d, "weight_sum", 1.0)),
        pin=getattr(d, "pin", None),
    )


def batch_support(d) -> tuple[Hashable, GroupFactory] | None:
    """(group key, group factory) when ``d`` offers group evaluation and its ``batch_key()`` is not None, else None.

    The key includes the factory, so only experts whose classes share one ``eps_group`` are grouped.
    """
    key_fn = getattr(d, "batch_key", None)
    factory = getattr(type(d), "eps_group", None)
    if key_fn is None or factory is None:
        return None
    key = key_fn()
    return None if key is None else ((factory, key), factory)
