"""Weighted composition of denoisers: ε_comp = Σ_i w_i ε_i(x_t, t, obs), itself a denoiser.

Modes:

- ``blend``: weights are normalised to sum to 1 (their sum must be positive). This is the
  paper's weighted average of scores, sampling p_1^w p_2^(1-w).
- ``product``: weights are used as given. (1, 1) targets p_1·p_2; a negative weight subtracts a
  policy, as in Composable Diffusion's negation.

A composition is a :class:`~motioncomp.sampling.denoiser.Denoiser`, so compositions nest; nested
compositions are flattened into their leaf experts with multiplied weights, which is the same
sum (a nested composition equals the flat one) and lets all leaves be evaluated together.

Speed: leaf experts that offer group evaluation (``batch_key`` and ``eps_group``, see
:mod:`motioncomp.sampling.denoiser`) are grouped by :func:`~motioncomp.sampling.groups.group_experts`
and each group is evaluated by the evaluator its experts provide; the rest are called one by one.

Guides: a leaf with ``eps_given(x, t, obs, prior_eps)`` (a constraint, :mod:`motioncomp.constraints`) is
evaluated after all the others, given their weighted ε sum (the prior's), since its ε acts on the prior's x0
estimate; it counts 0 in ``weight_sum`` when it says so (it carries no noise). Its ``log_potential`` gives
the potential that ``smc`` twists the particle weights with (:meth:`Composition.log_potential`).

Pin: a composition may carry an end ``pin`` (:mod:`motioncomp.sampling.pin`), which every sampler applies and
which its guides apply to their x0 estimates (``pin`` attribute).
"""

from __future__ import annotations

import math
from typing import Literal, Sequence

import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.compatibility import check_compatible
from motioncomp.sampling.denoiser import ExpertGroup, denoiser_info
from motioncomp.sampling.groups import Batching, group_experts

MODES = ("blend", "product")


def normalise_weights(weights: Sequence[float], mode: str, n: int) -> list[float]:
    """Validated weights: ``n`` finite numbers, normalised to sum 1 in ``blend`` mode."""
    if mode not in MODES:
        raise MotioncompError(f"unknown composition mode '{mode}' (valid: {', '.join(MODES)})")
    try:
        w = [float(v) for v in weights]
    except (TypeError, ValueError):
        raise MotioncompError(f"weights must be numbers, got {weights!r}") from None
    if len(w) != n:
        raise MotioncompError(f"got {len(w)} weights for {n} denoisers")
    if not all(math.isfinite(v) for v in w) or not math.isfinite(sum(abs(v) for v in w) * 2):
        raise MotioncompError(f"weights must be finite (their sum too), got {w}")
    if mode == "blend":
        total = sum(w)
        if not total > 0:
            raise MotioncompError(f"blend mode needs weights with a positive sum, got {w} (sum {total})")
        w = [v / total for v in w]
    return w


class Composition:
    """A weighted sum of the ε of several compatible denoisers (see the module docstring)."""

    def __init__(self, denoisers: Sequence, weights: Sequence[float], mode: Literal["blend", "product"] = "blend",
                 *, names: Sequence[str] | None = None, batching: Batching = "auto", pin=None):
        denoisers = list(denoisers)
        check_compatible(denoisers, names)
        self.mode = mode
        self.weights = normalise_weights(weights, mode, len(denoisers))
        self.denoisers = denoisers
        first = denoiser_info(denoisers[0])
        self.schedule = first.schedule
        self.clip_range = first.clip_range
        self.x0_bounds = first.x0_bounds  # compatible denoisers share one representation, so one joint box
        self.signature = first.signature
        self.event_shape = first.event_shape
        self.device = first.device
        self.leaves, self.leaf_weights = self._flatten()
        # Bounds the curvature of the composed log-density (used by the ULA step-size cap).
        self.positive_weight_sum = sum(w * denoiser_info(d).positive_weight_sum
                                       for d, w in zip(self.leaves, self.leaf_weights) if w > 0)
        # Counts how often the noise enters the composed ε; the samplers' last step divides it out.
        self.weight_sum = sum(w * denoiser_info(d).weight_sum for d, w in zip(self.leaves, self.leaf_weights))
        prior = [i for i, d in enumerate(self.leaves) if not callable(getattr(d, "eps_given", None))]
        self.guides = [(self.leaves[i], self.leaf_weights[i]) for i in range(len(self.leaves)) if i not in prior]
        for d, w in self.guides:
            if w < 0:
                raise MotioncompError(f"constraint {getattr(d, 'name', type(d).__name__)} has weight {w:g}: a constraint "
                                      "takes a weight >= 0 (a negated constraint is an attractor)")
        self.pin = pin
        for d, _ in self.guides:
            d.pin = pin
        self.groups: list[ExpertGroup] = group_experts([self.leaves[i] for i in prior],
                                                       [self.leaf_weights[i] for i in prior], batching)

    def _flatten(self) -> tuple[list, list[float]]:
        leaves: list = []
        weights: list[float] = []
        for d, w in zip(self.denoisers, self.weights):
            if isinstance(d, Composition):
                leaves += d.leaves
                weights += [w * v for v in d.leaf_weights]
            else:
                leaves.append(d)
                weights.append(w)
        return leaves, weights

    def __len__(self) -> int:
        return len(self.leaves)

    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """Σ_i w_i ε_i(x, t, obs) over the leaf experts (guides last, given the others' sum)."""
        out = None
        for g in self.groups:
            e = g.weighted_eps(x, t, obs)
            out = e if out is None else out + e
        return self._add_guides(out, x, t, obs)

    def _guide_terms(self, prior, x, t, obs) -> list[tuple[float, torch.Tensor]]:
        return [(w, d.eps_given(x, t, obs, prior)) for d, w in self.guides]

    def _add_guides(self, prior, x, t, obs):
        out = prior
        for w, e in self._guide_terms(prior, x, t, obs):
            out = w * e if out is None else out + w * e
        return out

    def log_potential(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None,
                      prior_eps: torch.Tensor | None) -> torch.Tensor | None:
        """Σ w_i log G_i(x, t) over the guides that have a ``log_potential`` (None when none has); (B,)."""
        out = None
        for d, w in self.guides:
            fn = getattr(d, "log_potential", None)
            if callable(fn):
                term = w * fn(x, t, obs, prior_eps)
                out = term if out is None else out + term
        return out

    def expert_eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> list[tuple[float, torch.Tensor]]:
        """(w_i, ε_i(x, t, obs)) for every leaf expert, group by group (the order of :attr:`groups`).

        Groups that offer ``expert_eps`` evaluate their experts together; for the others each expert's
        ``eps`` is called. The guides come last (the final ``len(self.guides)`` pairs). Σ_i w_i ε_i equals :meth:`eps` up to the order of summation.
        """
        out: list[tuple[float, torch.Tensor]] = []
        for g in self.groups:
            each = g.expert_eps(x, t, obs) if hasattr(g, "expert_eps") else [e.eps(x, t, obs) for e in g.experts]
            out += list(zip(g.weights, each))
        if self.guides:  # last, given the others' sum (see the module docstring)
            out += self._guide_terms(sum(w * e for w, e in out) if out else None, x, t, obs)
        return out

    def energy(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """Σ_i w_i E_i(x, t, obs) per sample over the leaf experts, which must all have an ``energy``."""
        out = None
        for d, w in zip(self.leaves, self.leaf_weights):
            if not callable(getattr(d, "energy", None)):
                raise MotioncompError(f"expert {type(d).__name__} has no energy (needs --parameterisation energy)")
            term = w * d.energy(x, t, obs)
            out = term if out is None else out + term
        return out

    def spec(self) -> dict:
        """JSON-able description: mode, the weights as given after normalisation, and the leaf weights."""
        return {"mode": self.mode, "weights": self.weights, "leaf_weights": self.leaf_weights,
                "batching": [g.kind for g in self.groups]}

    def __repr__(self) -> str:
        return f"Composition(mode={self.mode!r}, weights={self.weights}, n_leaves={len(self.leaves)})"
