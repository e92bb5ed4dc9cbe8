"""Evaluate several experts' weighted ε together: one vmapped call when they share an architecture.

An expert is *batchable* when it follows the ``Policy`` interface: ``eps(x, t, obs) ==
model(x, t, cond(obs))`` with ``model`` an ``nn.Module``. Batchable experts with the same module
class and the same parameter/buffer names, shapes, dtypes and device form one group whose
parameters are stacked once (``torch.func.stack_module_state``) and run through
``torch.func.vmap(functional_call)``; every other expert is called in a Python loop.

Batchable experts outside a vmap group are called as ``model(x, t, cond)`` in a loop
(``"models"``), with each expert's ``cond(obs)`` computed once per ``obs`` tensor rather than at
every step; anything else through ``eps`` (``"loop"``).

``auto`` = ``models``: measured on the 2-core CPU (``bench_eval_cost``, cpu preset, n=100, one
thread, candidates interleaved), composed/(N x single) cost for N = 2, 3 was 1.00/0.98 (models),
1.08/1.18 (vmap), 1.01/0.89 (loop), single 77 ms; earlier, non-interleaved runs at n=1 and n=16
also had vmap slowest (1.89/1.50 and 1.38/1.11). torch has no vmap batching rule for CPU flash
attention (it falls back to a per-expert loop) and vmap adds its own per-op overhead. ``vmap``
stays available (tested to agree with the loop) for accelerators, where fewer kernel launches
may pay; it is unmeasured there.
"""

from __future__ import annotations

import copy
import warnings
from typing import Literal, Sequence

import torch
from torch.func import functional_call, stack_module_state, vmap

from motioncomp.errors import MotioncompError

BATCHINGS = ("auto", "vmap", "models", "loop")


def is_batchable(d) -> bool:
    """Whether ``d`` exposes ``model`` (nn.Module) and ``cond`` as the Policy interface does."""
    return isinstance(getattr(d, "model", None), torch.nn.Module) and callable(getattr(d, "cond", None))


def architecture_key(model: torch.nn.Module) -> tuple:
    """Module class plus (name, shape, dtype, device) of every parameter and buffer."""
    tensors = list(model.named_parameters()) + list(model.named_buffers())
    return (type(model),) + tuple((n, tuple(p.shape), p.dtype, str(p.device)) for n, p in tensors)


class ExpertGroup:
    """Experts evaluated together; ``kind``: ``"vmap"`` (stacked weights), ``"models"`` or ``"loop"``."""

    def __init__(self, experts: Sequence, weights: Sequence[float], kind: Literal["vmap", "models", "loop"]):
        self.experts, self.weights, self.kind = list(experts), [float(w) for w in weights], kind
        self._w: dict[tuple, torch.Tensor] = {}
        self._cond_obs: torch.Tensor | None = None
        self._conds: list[torch.Tensor] = []
        if kind == "vmap":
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
        """Each expert's ``cond(obs)``, recomputed only when a different ``obs`` tensor comes in."""
        if obs is not self._cond_obs:
            self._conds = [e.cond(obs) for e in self.experts]
            self._cond_obs = obs
        return self._conds

    def _expanded_conds(self, obs: torch.Tensor, batch: int) -> list[torch.Tensor]:
        return [c.expand(batch, -1) if c.shape[0] == 1 and batch > 1 else c for c in self.conds(obs)]

    def weighted_eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor | None) -> torch.Tensor:
        """Σ_i w_i ε_i(x, t, obs) over this group."""
        if self.kind == "vmap":
            cond = torch.stack(self._expanded_conds(obs, x.shape[0]))
            with warnings.catch_warnings():  # torch warns at every call that CPU flash attention has no vmap rule
                warnings.filterwarnings("ignore", message=".*batching rule.*")
                eps = self._call(self.params, self.buffers, x, t, cond)  # (N, B, *event)
            return torch.tensordot(self._weights(eps), eps, dims=1)
        if self.kind == "models":
            terms = (w * e.model(x, t, c) for e, w, c in zip(self.experts, self.weights,
                                                                    self._expanded_conds(obs, x.shape[0])))
        else:
            terms = (w * e.eps(x, t, obs) for e, w in zip(self.experts, self.weights))
        out = None
        for term in terms:
            out = term if out is None else out + term
        return out


def group_experts(experts: Sequence, weights: Sequence[float],
                  batching: Literal["auto", "vmap", "models", "loop"] = "auto") -> list[ExpertGroup]:
    """Split experts into groups: shared-architecture groups (vmap or models, see the module docstring) and one
    ``loop`` group for the rest; ``batching="loop"`` calls every expert's ``eps``."""
    if batching not in BATCHINGS:
        raise MotioncompError(f"unknown batching '{batching}' (valid: {', '.join(BATCHINGS)})")
    groups: dict[tuple, list[int]] = {}
    rest: list[int] = []
    for i, e in enumerate(experts):
        if batching != "loop" and is_batchable(e):
            groups.setdefault(architecture_key(e.model), []).append(i)
        else:
            rest.append(i)
    kind = "models" if batching == "auto" else batching
    out = []
    for idx in groups.values():
        group_kind = "models" if kind == "vmap" and len(idx) < 2 else kind
        out.append(ExpertGroup([experts[i] for i in idx], [weights[i] for i in idx], group_kind))
    if rest:
        rest.sort()
        out.append(ExpertGroup([experts[i] for i in rest], [weights[i] for i in rest], "loop"))
    return out
