"""End pinning: the last rows of every sample fixed to a per-sample goal, at every level (inpainting the end).

Diffusion planners that reach their goal fix it rather than guide towards it: Motion Planning Diffusion leaves
the last control points out of the generated variable, EDMP and Potential-Based Diffusion Motion Planning
overwrite the last states after every step. An :class:`EndPin` holds, per sample, the values of the last
``rows`` rows of x (the model's units) and the samplers apply it:

- every x0 estimate (:meth:`StepContext.x0`) and the returned sample have their pinned rows replaced, so the
  ancestral step draws the pinned rows of x_prev from q(x_prev | x_t, x0 = goal), the forward chain of the
  goal itself: x_t stays consistent with the pin at every level;
- DDIM re-derives ε on the pinned rows from x_t and the pinned x0 (:meth:`eps_for`), so its deterministic
  step keeps x_t = √ᾱ x0 + √(1-ᾱ) ε there;
- MCMC moves (ula, uhmc, smc's moves) leave the pinned rows of x_t where they are (:meth:`hold`): they sample
  the free rows given the pinned ones;
- constraint experts (:mod:`motioncomp.constraints.expert`) pin their x0 before and after every guidance step,
  so a guide never pulls the end away.

The policies are conditioned on q0 only, so this is inpainting, not conditioning: the free rows follow the
prior given the pinned ones only as far as the network's ε carries that information (docs/obstacles.md
measures what it does to the distribution). Under smc the particles are copies of the rows (``obs`` repeated),
so a pin of n rows applies to n·p particles by tiling.
"""

from __future__ import annotations

import numpy as np
import torch

from motioncomp.runtime.errors import MotioncompError

# Rows pinned per representation kind: for a clamped cubic B-spline the last control point is the end state,
# and three equal last control points give zero end velocity and acceleration; for delta_q the last states.
END_ROWS = {"bspline": 3, "delta_q": 3}


class EndPin:
    """The last ``rows`` rows of x fixed to ``value`` (n, rows, dof), one per sample (see the module docstring).

    ``active`` (n,) bool marks the samples that are pinned (default all); the others are left free.
    """

    def __init__(self, value: torch.Tensor, active: torch.Tensor | None = None):
        value = torch.as_tensor(value)
        if value.ndim != 3 or value.shape[1] < 1 or not bool(torch.isfinite(value).all()):
            raise MotioncompError(f"an end pin needs finite values of shape (n, rows, dof), got {tuple(value.shape)}")
        self.value, self.rows = value, int(value.shape[1])
        self.active = torch.ones(value.shape[0], dtype=torch.bool) if active is None else torch.as_tensor(active)
        if self.active.shape != (value.shape[0],):
            raise MotioncompError(f"an end pin's active mask must have shape ({value.shape[0]},)")
        self._cache: dict = {}

    def __len__(self) -> int:
        return int(self.value.shape[0])

    def _mask_value(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(mask, value) shaped like x: the pinned rows of the active samples, tiled over x's particle copies."""
        key = (tuple(x.shape), x.dtype, x.device)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        n = len(self)
        if x.ndim != 3 or x.shape[0] % n or x.shape[1] < self.rows or x.shape[2] != self.value.shape[2]:
            raise MotioncompError(f"an end pin of {n} samples x {self.rows} rows does not fit samples {tuple(x.shape)}")
        reps = x.shape[0] // n
        mask = torch.zeros(x.shape, dtype=torch.bool)
        mask[:, -self.rows:] = True
        mask &= self.active.repeat(reps)[:, None, None]
        value = torch.zeros(x.shape, dtype=x.dtype)
        value[:, -self.rows:] = self.value.to(x.dtype).repeat(reps, 1, 1)
        hit = self._cache[key] = (mask.to(x.device), value.to(x.device))
        return hit

    def apply(self, x0: torch.Tensor) -> torch.Tensor:
        """``x0`` with the pinned rows replaced by the goal's values."""
        mask, value = self._mask_value(x0)
        return torch.where(mask, value, x0)

    def hold(self, new: torch.Tensor, old: torch.Tensor) -> torch.Tensor:
        """``new`` with the pinned rows taken from ``old`` (an MCMC move leaves them where they were)."""
        mask, _ = self._mask_value(new)
        return torch.where(mask, old, new)

    def eps_for(self, x: torch.Tensor, x0: torch.Tensor, eps: torch.Tensor, a: float) -> torch.Tensor:
        """``eps`` with the pinned rows re-derived from x_t and the pinned x0 at ᾱ = ``a``: (x − √ᾱ x0)/√(1−ᾱ)."""
        mask, _ = self._mask_value(x)
        return torch.where(mask, (x - a**0.5 * x0) / (1.0 - a) ** 0.5, eps)


def end_pin(representation, q_goal: np.ndarray, q0: np.ndarray, rows: int | None = None,
            active: np.ndarray | None = None) -> EndPin:
    """The pin of each sample's end to its joint goal q_goal (n, dof), for starts q0 (n, dof) in ``representation``'s
    units: the last ``rows`` rows (default :data:`END_ROWS` of its kind) set to (q_goal − q0) / scale.

    For a B-spline this puts the last ``rows`` control points at the goal: the trajectory ends there, at rest
    with zero acceleration when rows >= 3. ``active`` (n,) bool: the samples to pin (default all).
    """
    q_goal, q0 = np.asarray(q_goal, dtype=np.float64), np.asarray(q0, dtype=np.float64)
    if q_goal.shape != q0.shape or q_goal.ndim != 2:
        raise MotioncompError(f"joint goals {q_goal.shape} and starts {q0.shape} must both be (n, dof)")
    k = END_ROWS.get(representation.kind) if rows is None else int(rows)
    if k is None:
        raise MotioncompError(f"a {representation.kind} representation cannot pin its end (its last row is not the end)")
    if k < 1:
        raise MotioncompError(f"an end pin needs at least 1 row, got {k}")
    row = (q_goal - q0) / representation.scale
    value = torch.as_tensor(np.repeat(row[:, None], k, axis=1))
    return EndPin(value, None if active is None else torch.as_tensor(np.asarray(active, dtype=bool)))
