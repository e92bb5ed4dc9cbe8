"""Ways to sample a skill in per-start scenes, each one sample per scene: the raw skill, rejection, our constraint
experts under any sampler (smc twists its weights with the same cost), Motion-Planning-Diffusion-style guidance,
repair of the raw sample (SDEdit) and trajectory optimisation from the raw sample (OMPL's planner:
:mod:`motioncomp.constraints.planner`). Given joint goals ``q_goal`` (N, 7), every guided method pins its end
there (:mod:`motioncomp.sampling.pin`), as MPD, EDMP and Potential-Based Diffusion Motion Planning do. What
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
from motioncomp.sampling.pin import end_pin
from motioncomp.sampling.repair import repair_sample
from motioncomp.sampling.samplers import sample
from motioncomp.scene.collide import SceneChecker
from motioncomp.scene.shapes import Scene

MPD_STEPS, MPD_LEVELS, MPD_INNER, MPD_OBSTACLE_WEIGHT = 15, 0.25, 4, 10.0
REPAIR_FRACTION = 0.3  # of the levels the raw sample is noised back to (the levels the expert acts on)
OURS_EXPERT = {"steps": 1, "step_size": 3e-3}  # one inner step per evaluation, 1.5x the default step (docs/obstacles.md)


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
    guidance_step: float | None = None  # rad: the median over guided evaluations of the largest x̂0 change per sample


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


def pin_of(prior, q_goal: np.ndarray | None, q0: np.ndarray):
    """The end pin of joint goals q_goal (N, 7) for starts q0 in ``prior``'s representation, or None without goals."""
    return None if q_goal is None else end_pin(policies_of(prior)[0].representation, q_goal, q0)


def _run(prior, q0: np.ndarray, generator: torch.Generator, sampler: str, steps: int | None, options: dict,
         cost_factory=None, weight: float = 1.0, expert_options: dict | None = None,
         q_goal: np.ndarray | None = None, x_raw: np.ndarray | None = None, fraction: float = 0.0) -> MethodRun:
    pols = policies_of(prior)
    counter = Counter(pols)
    t0 = time.perf_counter()
    try:
        comp, pin = prior, pin_of(prior, q_goal, q0)
        experts = [] if cost_factory is None else [
            ConstraintExpert(counter.wrap(cost_factory()), pols[0], **(expert_options or {}))]
        comp = constrain(prior, experts, [weight], pin=pin)
        obs = torch.as_tensor(q0, dtype=torch.float32)
        if x_raw is not None:
            x = repair_sample(comp, torch.as_tensor(x_raw, dtype=torch.float32), obs=obs, fraction=fraction,
                              steps=steps, generator=generator)
        else:
            x = sample(comp, len(q0), obs=obs, sampler=sampler, steps=steps, generator=generator, **options)
        q = pols[0].representation.decode(x.double().cpu(), torch.as_tensor(q0, dtype=torch.float64)).numpy()
    finally:
        counter.close()
    n, moves = len(q0), [v for e in experts for v in e.displacements]
    step = float(np.median(moves)) * pols[0].representation.scale if moves else None
    return MethodRun(q, time.perf_counter() - t0, counter.eps / n, counter.cost / n, x.cpu().numpy(), guidance_step=step)


def raw(prior, q0: np.ndarray, generator: torch.Generator, sampler: str = "ddpm", steps: int | None = None,
        options: dict | None = None) -> MethodRun:
    """The skill without constraints at the start states q0 (N, 7)."""
    return _run(prior, q0, generator, sampler, steps, dict(options or {}))


def constrained(prior, scenes: Sequence[Scene], q0: np.ndarray, generator: torch.Generator, sampler: str,
                steps: int | None = None, options: dict | None = None, margin: float = 0.02,
                weight: float = 1.0, expert: dict | None = OURS_EXPERT, goals: np.ndarray | None = None,
                q_goal: np.ndarray | None = None) -> MethodRun:
    """Our constraint expert (each row's scene and, where given, its end-effector goal (N, 3): :class:`SceneSetCost`;
    ``expert``: its steps, step_size, levels) composed with ``prior`` under ``sampler`` (smc also twists its
    particle weights with the cost); with joint goals ``q_goal`` (N, 7) the end is pinned there."""
    return _run(prior, q0, generator, sampler, steps, dict(options or {}),
                lambda: SceneSetCost(scenes, q0, margin, goals=goals), weight, expert, q_goal)


def repair(prior, x_raw: np.ndarray, scenes: Sequence[Scene], q0: np.ndarray, generator: torch.Generator,
           q_goal: np.ndarray | None = None, fraction: float = REPAIR_FRACTION, steps: int | None = None,
           margin: float = 0.02, expert: dict | None = OURS_EXPERT) -> MethodRun:
    """The raw sample x_raw (N, rows, 7) noised to ``fraction`` of the levels and denoised again (ddpm) with our
    expert and the pin (SDEdit), so a motion that only grazes an obstacle changes little."""
    return _run(prior, q0, generator, "ddpm", steps, {}, lambda: SceneSetCost(scenes, q0, margin), 1.0, expert,
                q_goal, x_raw, fraction)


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
                 margin: float = 0.02, goals: np.ndarray | None = None, q_goal: np.ndarray | None = None) -> MethodRun:
    """MPD-style guidance: DDIM with 15 steps, the MPD cost's gradient (with the goals (N, 3), where given) on
    the x0 estimate on the last 25% of levels, 4 inner steps each (the guided estimate replaces the prior's);
    with joint goals ``q_goal`` (N, 7) the end is pinned there, as MPD conditions on its goal."""
    opts = {"steps": MPD_INNER, "levels": MPD_LEVELS, "step_size": DEFAULT_STEP_SIZE / MPD_OBSTACLE_WEIGHT}
    return _run(prior, q0, generator, "ddim", MPD_STEPS, {},
                lambda: MpdCost(SceneSetCost(scenes, q0, margin, goals=goals)), 1.0, opts, q_goal)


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
                            iterations: int = 50, margin: float = 0.02, goals: np.ndarray | None = None,
                            q_goal: np.ndarray | None = None) -> MethodRun:
    """Gradient descent without the prior, over the representation's rows (12 control points per joint for the
    B-spline policies) from the raw sample ``x_raw`` (N, rows, 7), on the MPD cost (clearance × 10 with the
    goals, where given, plus smoothness), ``iterations`` steps of the obstacle expert's step size; with joint
    goals ``q_goal`` (N, 7) the end rows are pinned there before and after every step."""
    cost = MpdCost(SceneSetCost(scenes, q0, margin, goals=goals))
    pin = None if q_goal is None else end_pin(representation, q_goal, q0)
    keep = (lambda z: z) if pin is None else pin.apply  # noqa: E731
    t0 = time.perf_counter()
    z = keep(torch.as_tensor(x_raw, dtype=torch.float64).clone())
    obs = torch.as_tensor(q0, dtype=torch.float64)
    step = DEFAULT_STEP_SIZE / MPD_OBSTACLE_WEIGHT
    with torch.inference_mode(False), torch.enable_grad():
        for _ in range(iterations):
            z.requires_grad_(True)
            (g,) = torch.autograd.grad(cost(representation.decode(z, obs)).sum(), z)
            z = keep((z - step * g).detach())
    q = representation.decode(z, obs).numpy()
    return MethodRun(q, time.perf_counter() - t0, 0.0, float(iterations), z.numpy())
