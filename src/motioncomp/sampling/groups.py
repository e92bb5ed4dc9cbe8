"""Split the experts of a composition into groups that are evaluated together.

Experts whose :func:`~motioncomp.sampling.denoiser.batch_support` gives the same key form one
group, built by their class's ``eps_group`` (for trained policies:
:mod:`motioncomp.diffusion.batch`); every other expert goes to one :class:`LoopGroup` that calls
each ``eps`` in turn. Groups keep the order in which their first expert appears, the loop group
comes last, and within a group the experts keep their order, so the sum is taken in a fixed order.
"""

from __future__ import annotations

from typing import Literal, Sequence

import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.denoiser import ExpertGroup, GroupFactory, batch_support

BATCHINGS = ("auto", "vmap", "models", "loop")
Batching = Literal["auto", "vmap", "models", "loop"]


class LoopGroup:
    """Experts called one by one through their own ``eps``."""

    kind = "loop"

    def __init__(self, experts: Sequence, weights: Sequence[float]):
        self.experts, self.weights = list(experts), [float(w) for w in weights]

    def weighted_eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """Σ_i w_i ε_i(x, t, obs), summed in expert order."""
        out = None
        for e, w in zip(self.experts, self.weights):
            term = w * e.eps(x, t, obs)
            out = term if out is None else out + term
        return out

    def expert_eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> list[torch.Tensor]:
        """Each expert's own (unweighted) ε(x, t, obs), in expert order."""
        return [e.eps(x, t, obs) for e in self.experts]


def group_experts(experts: Sequence, weights: Sequence[float], batching: Batching = "auto") -> list[ExpertGroup]:
    """Groups of experts that offer group evaluation (see the module docstring), then one loop group for the rest.

    ``batching`` goes to each group factory (``auto``, ``vmap`` or ``models``); ``loop`` calls every
    expert's ``eps``.
    """
    if batching not in BATCHINGS:
        raise MotioncompError(f"unknown batching '{batching}' (valid: {', '.join(BATCHINGS)})")
    groups: dict[object, tuple[GroupFactory, list[int]]] = {}
    rest: list[int] = []
    for i, e in enumerate(experts):
        support = batch_support(e) if batching != "loop" else None
        if support is None:
            rest.append(i)
        else:
            key, factory = support
            groups.setdefault(key, (factory, []))[1].append(i)
    out: list[ExpertGroup] = [factory([experts[i] for i in idx], [weights[i] for i in idx], batching)
                              for factory, idx in groups.values()]
    if rest:
        out.append(LoopGroup([experts[i] for i in rest], [weights[i] for i in rest]))
    return out
