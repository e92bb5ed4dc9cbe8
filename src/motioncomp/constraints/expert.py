"""A trajectory cost as a denoiser-protocol expert: guidance on the prior's x0 estimate.

At level t the composition hands the expert the prior's ε (the weighted sum of the other experts'), from
which x̂0 = (x_t − σ_t ε̂)/√ᾱ_t (clipped and clamped into the joint box like the samplers'). The expert takes
``steps`` gradient steps x ← x − η ∇C(decode(x)) from x̂0, each element's step capped at ``max_step`` where one is
given (the cost is differentiated through the representation's decode, so B-spline policies work) and returns

    ε_c = (√ᾱ_t / σ_t) (x̂0 − x̂0_K),

so that in the composition Σ w_i ε_i + λ ε_c the sampler's x0 estimate becomes x̂0 − λ (x̂0 − x̂0_K): weight 1
is the guided estimate itself (Motion Planning Diffusion's x0 guidance), weight 0 the prior's. Only on the
less noisy levels t < ``levels``·T; elsewhere ε_c = 0. The expert carries no noise, so it counts 0 in the
composition's weight sum (the samplers' last step). Without a prior ε (used alone) x̂0 = x_t/√ᾱ_t.

``log_potential`` = −C(decode(x̂0)) on the same levels (0 elsewhere; for t < 0, x itself is clean): the
potential that ``smc`` twists its particle weights with.

``energy`` = C(decode(x_t/√ᾱ_t)) on the same levels (0 elsewhere): what ``mala`` and ``hmc`` add, weighted, to
the policies' energies, so their accept/reject tests the composed density p_t(x)·exp(−λ C) at each guided
level (exactly the tilted product p_0·exp(−λ C) at the last). The measurements behind the defaults:
docs/constraints.md.

With an end ``pin`` (set by the composition that holds the expert, :mod:`motioncomp.sampling.pin`) the pinned
rows of x̂0 are the goal's before and after every gradient step, so ε_c is zero there and the guidance moves
only the free rows.
"""

from __future__ import annotations

import math
from typing import Callable

import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.denoiser import denoiser_info
from motioncomp.sampling.steps import alpha_bar, clamp_to

Cost = Callable[[torch.Tensor], torch.Tensor]  # q (B, L+1, 7) float64 -> (B,)
DEFAULT_STEPS = 4  # inner gradient steps per level (docs/constraints.md: the goal needs them, obstacles not)
DEFAULT_STEP_SIZE = 2e-3  # units of x per unit of cost gradient (costs in cm², docs/constraints.md)
DEFAULT_LEVELS = 0.3  # the fraction of the levels, from the clean end, where the guidance acts


class ConstraintExpert:
    """ε of a trajectory cost (see the module docstring); ``like``: the policy whose x it reads (a Policy)."""

    weight_sum = 0.0
    positive_weight_sum = 0.0
    pin = None  # an EndPin, set by the Composition that holds this expert

    def __init__(self, cost: Cost, like, *, steps: int = DEFAULT_STEPS, step_size: float = DEFAULT_STEP_SIZE,
                 levels: float = DEFAULT_LEVELS, name: str | None = None, max_step: float | None = None):
        rep = getattr(like, "representation", None)
        if rep is None:
            raise MotioncompError(f"a constraint needs a policy with a representation, got {type(like).__name__}")
        if not (isinstance(steps, int) and steps >= 1):
            raise MotioncompError(f"constraint steps must be a positive integer, got {steps!r}")
        if not (math.isfinite(step_size) and step_size > 0):
            raise MotioncompError(f"constraint step_size must be a positive number, got {step_size!r}")
        if not 0.0 < levels <= 1.0:
            raise MotioncompError(f"constraint levels must be a fraction in (0, 1], got {levels!r}")
        if max_step is not None and not (math.isfinite(max_step) and max_step > 0):
            raise MotioncompError(f"constraint max_step must be a positive number, got {max_step!r}")
        info = denoiser_info(like)
        self.cost, self.representation = cost, rep
        self.schedule, self.clip_range, self.event_shape = info.schedule, info.clip_range, info.event_shape
        self.x0_bounds, self.device = info.x0_bounds, info.device
        self.steps, self.step_size, self.levels = steps, float(step_size), float(levels)
        self.max_step = None if max_step is None else float(max_step)
        self.displacements: list[float] = []  # per guided evaluation: the mean over samples of max |x̂0 − x̂0_K|
        self.name = name or getattr(cost, "name", type(cost).__name__)
        self.t_max = levels * self.schedule.T

    def _active(self, t: torch.Tensor) -> int | None:
        level = int(t.reshape(-1)[0])
        return level if level < self.t_max else None

    def _x0(self, x: torch.Tensor, level: int, obs, prior_eps) -> torch.Tensor:
        a = alpha_bar(self.schedule, level)
        x0 = x if prior_eps is None else x - math.sqrt(1.0 - a) * prior_eps
        x0 = x0 / math.sqrt(a)
        if self.clip_range is not None:
            x0 = x0.clamp(-self.clip_range, self.clip_range)
        return self._pinned(clamp_to(x0, None if self.x0_bounds is None else self.x0_bounds(obs)))

    def _pinned(self, x0: torch.Tensor) -> torch.Tensor:
        return x0 if self.pin is None else self.pin.apply(x0)

    def trajectory_cost(self, x0: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """C(decode(x0)) per sample (B,), in float64 (differentiable when x0 requires grad)."""
        q = self.representation.decode(x0.double(), obs.double())
        return self.cost(q)

    def guided_x0(self, x0: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """x0 after ``steps`` gradient steps on the cost (float64; the pinned rows held at the pin's goal after each),
        computed with autograd even under inference mode."""
        with torch.inference_mode(False), torch.enable_grad():
            z, q0 = x0.detach().clone().double(), obs.detach().clone().double()
            for _ in range(self.steps):
                z.requires_grad_(True)
                (g,) = torch.autograd.grad(self.trajectory_cost(z, q0).sum(), z)
                move = self.step_size * g
                if self.max_step is not None:  # a capped step cannot throw the sample away (MPD caps its steps too)
                    move = move.clamp(-self.max_step, self.max_step)
                z = self._pinned((z - move).detach())
        return z

    def eps_given(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor, prior_eps) -> torch.Tensor:
        """ε_c at (x, t) given the prior's ε (or None); zeros on the levels where the guidance does not act."""
        level = self._active(t)
        if level is None:
            return torch.zeros_like(x)
        a = alpha_bar(self.schedule, level)
        x0 = self._pinned(self._x0(x, level, obs, prior_eps).double())  # pinned in float64, as guided_x0's steps
        moved = self.guided_x0(x0, obs)
        self.displacements.append(float((x0 - moved).abs().flatten(1).amax(1).mean()))
        return ((math.sqrt(a) / math.sqrt(1.0 - a)) * (x0 - moved)).to(x.dtype)

    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """ε_c with x̂0 = x_t/√ᾱ_t (the expert alone, without a prior)."""
        return self.eps_given(x, t, obs, None)

    def log_potential(self, x: torch.Tensor, t, obs: torch.Tensor, prior_eps) -> torch.Tensor:
        """−C(decode(x̂0)) per sample (B,), float64; t < 0: x is clean; 0 where the guidance does not act."""
        level = int(torch.as_tensor(t).reshape(-1)[0])
        if level >= self.t_max:
            return torch.zeros(x.shape[0], dtype=torch.float64, device=x.device)
        x0 = x if level < 0 else self._x0(x, level, obs, prior_eps)
        return -self.trajectory_cost(x0, obs)

    def energy(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """C(decode(x/√ᾱ_t)) per sample (B,), float64, differentiable in x; 0 where the guidance does not act."""
        level = self._active(t)
        if level is None:
            return (0.0 * x).flatten(1).sum(1).double()  # keeps x in the graph for the samplers' autograd
        return self.trajectory_cost(self._x0(x, level, obs, None), obs)

    def __repr__(self) -> str:
        return f"ConstraintExpert({self.name}, steps={self.steps}, step_size={self.step_size}, levels={self.levels})"
