"""Several policies' weighted ε in one evaluator: the group evaluation that :class:`Policy` offers compositions.

Policies whose networks share an architecture (module class plus every parameter and buffer's
name, shape, dtype and device: :func:`architecture_key`) form one :class:`PolicyGroup`, which uses
``eps(x, t, obs) == model(x, t, cond(obs))`` to skip the per-call work of :meth:`Policy.eps`:

- ``models`` (also what ``auto`` means): one ``model(x, t, cond)`` call per policy, with each
  policy's ``cond(obs)`` computed once per ``obs`` tensor rather than at every step;
- ``vmap``: the parameters are stacked once (``torch.func.stack_module_state``) and all policies
  run in one ``torch.func.vmap(functional_call)``; a group of one falls back to ``models``.

Why ``auto`` is ``models``: docs/measurements.md.
"""

from __future__ import annotations

import copy
import warnings
from typing import Sequence

import torch
from torch.func import functional_call, stack_module_state, vmap

from motioncomp.runtime.errors import MotioncompError

POLICY_BATCHINGS = ("auto", "vmap", "models")


def architecture_key(model: torch.nn.Module) -> tuple:
    """Module class plus (name, shape, dtype, device) of every parameter and buffer."""
    tensors = list(model.named_parameters()) + list(model.named_buffers())
    return (type(model),) + tuple((n, tuple(p.shape), p.dtype, str(p.device)) for n, p in tensors)


class PolicyGroup:
    """Policies of one architecture evaluated together; ``kind``: ``"models"`` or ``"vmap"`` (see the module docstring)."""

    def __init__(self, experts: Sequence, weights: Sequence[float], batching: str = "auto"):
        if batching not in POLICY_BATCHINGS:
            raise MotioncompError(f"unknown policy batching '{batching}' (valid: {', '.join(POLICY_BATCHINGS)})")
        self.experts, self.weights = list(experts), [float(w) for w in weights]
        self.kind = "vmap" if batching == "vmap" and len(self.experts) >= 2 else "models"
        self._w: dict[tuple, torch.Tensor] = {}
        self._cond_obs: torch.Tensor | None = None
        self._conds: list[torch.Tensor] = []
        if self.kind == "vmap":
            models = [e.model for e in self.experts]
            self.params, self.buffers = stack_module_state(models)
            base = copy.deepcopy(models[0]).to("meta")

            def call(params, buffers, x, t, cond):
                return functional_call(base, (params, buffers), (x, t, cond))

            self._call = vmap(call, in_dims=(0, 0, None, None, 0))

    def _weights(self, like: torch.Tensor) -> torch.Tensor:
        key = (like.device, like.dtype)
        w = self._w.get(key)
        if w is None:
            w = self._w[key] = torch.tensor(self.weights, dtype=like.dtype, device=like.device)
        return w

    def conds(self, obs: torch.Tensor) -> list[torch.Tensor]:
        """Each policy's ``cond(obs)``, recomputed only when a different ``obs`` tensor comes in."""
        if obs is not self._cond_obs:
            self._conds = [e.cond(obs) for e in self.experts]
            self._cond_obs = obs
        return self._conds

    def _expanded_conds(self, obs: torch.Tensor, batch: int) -> list[torch.Tensor]:
        return [c.expand(batch, -1) if c.shape[0] == 1 and batch > 1 else c for c in self.conds(obs)]

    def _vmap_eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        cond = torch.stack(self._expanded_conds(obs, x.shape[0]))
        with warnings.catch_warnings():  # torch warns at every call that CPU flash attention has no vmap rule
            warnings.filterwarnings("ignore", message=".*batching rule.*")
            return self._call(self.params, self.buffers, x, t, cond)  # (N, B, *event)

    def expert_eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> list[torch.Tensor]:
        """Each policy's own (unweighted) ε(x, t, obs), in expert order."""
        if self.kind == "vmap":
            return list(self._vmap_eps(x, t, obs).unbind(0))
        return [e.model(x, t, c) for e, c in zip(self.experts, self._expanded_conds(obs, x.shape[0]))]

    def weighted_eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """Σ_i w_i ε_i(x, t, obs) over this group."""
        if self.kind == "vmap":
            eps = self._vmap_eps(x, t, obs)
            return torch.tensordot(self._weights(eps), eps, dims=1)
        out = None
        for e, w, c in zip(self.experts, self.weights, self._expanded_conds(obs, x.shape[0])):
            term = w * e.model(x, t, c)
            out = term if out is None else out + term
        return out
