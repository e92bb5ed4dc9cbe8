"""Ways to sample a skill in per-start scenes, each one sample per scene: the raw skill, rejection, our constraint
experts under any sampler (smc twists its weights with the same cost), Motion-Planning-Diffusion-style guidance
and trajectory optimisation from the raw sample (OMPL's planner: :mod:`motioncomp.constraints.planner`). What
each does exactly: docs/obstacles.md.

Every method returns a :class:`MethodRun`: joint trajectories (N, L+1, 7), the wall seconds, and per sample the
network ε-evaluations (rows through the policies' networks) and cost evaluations (rows through the cost).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch

from motioncomp.constraints.build import constrain
from motioncomp.constraints.expert import DEFAULT_STEP_SIZE, ConstraintExpert
from motioncomp.constraints.sceneset import SceneSetCost
from motioncomp.sampling.samplers import sample
from motioncomp.scene.collide import SceneChecker
from motioncomp.scene.shapes import Scene

MPD_STEPS, MPD_LEVELS, MPD_INNER, MPD_OBSTACLE_WEIGHT = 15, 0.25, 4, 10.0
OURS_EXPERT = {"steps": 1}  # one inner gradient step per evaluation: the samplers' own steps iterate (docs/obstacles.md)


@dataclass
class MethodRun:
    """One method's samples (N, L+1, 7) and cost: wall seconds, ε-evaluations and cost evaluations per sample."""

    q: np.ndarray
    seconds: float
    eps_evals: float
    cost_evals: float
    x: np.ndarray | None = None  # the representation's samples (N, rows, 7), where the method has them
    skipped: np.ndarray | None = None  # (N,) scenes the method did not attempt (a planner whose goal collides)
    failed: np.ndarray | None = None  # (N,) scenes where it found nothing


class Counter:
    """Counts rows through the policies' networks (forward hooks) and through a cost (a wrapper)."""

    def __init__(self, policies: Sequence):
        self.eps, self.cost = 0, 0
        self._hooks = [p.model.register_forward_hook(self._hook) for p in policies if hasattr(p, "model")]

    def _hook(self, module, args, output) -> None:
        self.eps += int(args[0].shape[0])

    def wrap(self, cost):
        """``cost`` that counts the rows it evaluates."""
        def counted(q: torch.Tensor) -> torch.Tensor:
            self.cost += int(q.shape[0])
            return cost(q)
        counted.name = getattr(cost, "name", "cost")
        return counted

    def close(self) -> None:
        """Remove the hooks."""
        for h in self._hooks:
            h.remove()


def policies_of(prior) -> list:
    """The policies of a policy or a composition."""
    return [d for d in getattr(prior, "denoisers", [prior]) if hasattr(d, "representation")]


def _run(prior, q0: np.ndarray, generator: torch.Generator, sampler: str, steps: int | None, options: dict,
         cost_factory=None, weight: float = 1.0, expert_options: dict | None = None) -> MethodRun:
    pols = policies_of(prior)
    counter = Counter(pols)
    t0 = time.perf_counter()
    try:
        comp = prior
        if cost_factory is not None:
            expert = ConstraintExpert(counter.wrap(cost_factory()), pols[0], **(expert_options or {}))
            comp = constrain(prior, [expert], [weight])
        obs = torch.as_tensor(q0, dtype=torch.float32)
        x = sample(comp, len(q0), obs=obs, sampler=sampler, steps=steps, generator=generator, **options)
        q = pols[0].representation.decode(x.double().cpu(), torch.as_tensor(q0, dtype=torch.float64)).numpy()
    finally:
        counter.close()
    n = len(q0)
    return MethodRun(q, time.perf_counter() - t0, counter.eps / n, counter.cost / n, x.cpu().numpy())


def raw(prior, q0: np.ndarray, generator: torch.Generator, sampler: str = "ddpm", steps: int | None = None,
        options: dict | None = None) -> MethodRun:
    """The skill without constraints at the start states q0 (N, 7)."""
    return _run(prior, q0, generator, sampler, steps, dict(options or {}))


def constrained(prior, scenes: Sequence[Scene], q0: np.ndarray, generator: torch.Generator, sampler: str,
                steps: int | None = None, options: dict | None = None, margin: float = 0.02,
                weight: float = 1.0, expert: dict | None = OURS_EXPERT, goals: np.ndarray | None = None) -> MethodRun:
    """Our constraint expert (each row's scene and, where given, its end-effector goal (N, 3): :class:`SceneSetCost`;
    ``expert``: its steps, step_size, levels) composed with ``prior`` under ``sampler`` (smc also twists its
    particle weights with the cost)."""
    return _run(prior, q0, generator, sampler, steps, dict(options or {}),
                lambda: SceneSetCost(scenes, q0, margin, goals=goals), weight, expert)


class MpdCost:
    """MPD's weighted sum: ``obstacle_weight`` × the clearance cost (with its goal term, where the scene set has
    goals) plus the smoothness cost (squared second differences of the joint path, centi-radians)."""

    name = "mpd"

    def __init__(self, clearance: SceneSetCost, obstacle_weight: float = MPD_OBSTACLE_WEIGHT):
        self.clearance, self.obstacle_weight = clearance, float(obstacle_weight)

    def __call__(self, q: torch.Tensor) -> torch.Tensor:
        """The cost (B,) of trajectories q (B, T, 7)."""
        smooth = (100.0 * (q[:, 2:] - 2 * q[:, 1:-1] + q[:, :-2])).square().flatten(1).sum(1)
        return self.obstacle_weight * self.clearance(q) + smooth


def mpd_guidance(prior, scenes: Sequence[Scene], q0: np.ndarray, generator: torch.Generator,
                 margin: float = 0.02, goals: np.ndarray | None = None) -> MethodRun:
    """MPD-style guidance: DDIM with 15 steps, the MPD cost's gradient (with the goals (N, 3), where given) on
    the x0 estimate on the last 25% of levels, 4 inner steps each (the guided estimate replaces the prior's)."""
    opts = {"steps": MPD_INNER, "levels": MPD_LEVELS, "step_size": DEFAULT_STEP_SIZE / MPD_OBSTACLE_WEIGHT}
    return _run(prior, q0, generator, "ddim", MPD_STEPS, {},
                lambda: MpdCost(SceneSetCost(scenes, q0, margin, goals=goals)), 1.0, opts)


def rejection(draws: np.ndarray, scenes: Sequence[Scene]) -> tuple[np.ndarray, np.ndarray]:
    """Per scene i, the first of draws[i] (D, L+1, 7) whose states touch none of scene i's obstacles (MuJoCo
    meshes), or its first draw when all do; returns the chosen paths (N, L+1, 7) and whether one was free (N,)."""
    out, found = [], []
    for d, s in zip(draws, scenes):
        hits = SceneChecker(s).collides(d)
        k = int(np.argmin(hits)) if not hits.all() else 0
        out.append(d[k])
        found.append(not hits.all())
    return np.stack(out), np.array(found, dtype=bool)


def trajectory_optimisation(representation, x_raw: np.ndarray, scenes: Sequence[Scene], q0: np.ndarray,
                            iterations: int = 50, margin: float = 0.02, goals: np.ndarray | None = None) -> MethodRun:
    """Gradient descent without the prior, over the representation's rows (12 control points per joint for the
    B-spline policies) from the raw sample ``x_raw`` (N, rows, 7), on the MPD cost (clearance × 10 with the
    goals, where given, plus smoothness), ``iterations`` steps of the obstacle expert's step size."""
    cost = MpdCost(SceneSetCost(scenes, q0, margin, goals=goals))
    t0 = time.perf_counter()
    z = torch.as_tensor(x_raw, dtype=torch.float64).clone()
    obs = torch.as_tensor(q0, dtype=torch.float64)
    step = DEFAULT_STEP_SIZE / MPD_OBSTACLE_WEIGHT
    with torch.inference_mode(False), torch.enable_grad():
        for _ in range(iterations):
            z.requires_grad_(True)
            (g,) = torch.autograd.grad(cost(representation.decode(z, obs)).sum(), z)
            z = (z - step * g).detach()
    q = representation.decode(z, obs).numpy()
    return MethodRun(q, time.perf_counter() - t0, 0.0, float(iterations), z.numpy())
