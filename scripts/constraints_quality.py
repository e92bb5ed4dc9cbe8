"""Where and how strongly constraint guidance acts: a sweep on an analytic trajectory prior with an obstacle.

The prior is a Gaussian over B-spline control points (6 per joint, spread 0.05 units) around a straight
joint-space motion from home, whose exact ε needs no network; a 4 cm ball sits on its mean hand path halfway.
For each (inner steps K, guided fraction of levels, step size, weight) it reports, over ``--n`` ddpm samples:
collision-free (MuJoCo contacts with the arm's collision meshes, every state), the hand's end shift from the
prior's mean end, the minimum sphere clearance, and the time. A prior that does not move is what the learned
reach policy is like (its demonstrations never detour: docs/constraints.md); this measures the guidance only.

    python scripts/constraints_quality.py [--n 16] [--radius 0.04] [--spread 0.05] [--sampler ddpm] [--goal-shift 0.06]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from motioncomp.commands.scenes import collisions
from motioncomp.constraints import constrain, scene_constraints
from motioncomp.diffusion.representation import Representation
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.kinematics import default_fk
from motioncomp.sampling.samplers import sample
from motioncomp.scene import Scene, Sphere
from motioncomp.scene.arm import min_clearance
from motioncomp.toy.trajectory_prior import GaussianTrajectories

H = 32


def main() -> None:
    """Print the sweep as markdown."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=16)
    ap.add_argument("--sampler", default="ddpm")
    ap.add_argument("--radius", type=float, default=0.04, help="the ball's radius (m)")
    ap.add_argument("--spread", type=float, default=0.05, help="the prior's standard deviation (units of x)")
    ap.add_argument("--goal-shift", type=float, default=None,
                    help="instead of the ball: a goal this far (m, +y) from the prior's mean end, tolerance 5 mm")
    a = ap.parse_args()
    torch.set_num_threads(1)
    rep = Representation.for_robot(kind="bspline:6", horizon=H)
    q0 = home_qpos()
    s = np.linspace(0, 1, H + 1)[:, None]
    q = q0 + s * np.array([0.6, 0.4, 0, 0.4, 0, 0.0, 0])
    prior = GaussianTrajectories(rep, rep.encode(q[None])[0], a.spread)
    ee = default_fk().ee(q)
    scene = Scene((Sphere(tuple(ee[H // 2]), a.radius),))
    obs = torch.tensor(np.tile(q0, (a.n, 1)), dtype=torch.float32)
    if a.goal_shift is not None:
        return goal_sweep(prior, ee[-1] + np.array([0.0, a.goal_shift, 0.0]), obs, a.sampler)
    grid = [(None, None, None, None), (1, 0.3, 2e-3, 1.0), (2, 0.3, 2e-3, 1.0), (4, 0.3, 2e-3, 1.0),
            (4, 0.15, 2e-3, 1.0), (4, 0.6, 2e-3, 1.0), (4, 0.3, 1e-3, 1.0), (4, 0.3, 4e-3, 1.0), (4, 0.3, 2e-3, 2.0)]
    print(f"| K | levels | step | weight | collision-free | end shift [cm] | min clearance [cm] | s |\n|---|---|---|---|---|---|---|---|")
    for k, levels, step, w in grid:
        den = prior if k is None else constrain(prior, scene_constraints(prior, scene, steps=k, levels=levels,
                                                                          step_size=step), [w])
        t = time.perf_counter()
        x = sample(den, a.n, obs=obs, sampler=a.sampler, generator=torch.Generator().manual_seed(0))
        dt = time.perf_counter() - t
        qs = rep.decode(x.double(), obs.double())
        free = 1.0 - collisions(scene, qs.numpy()).mean()
        shift = np.linalg.norm(default_fk().ee(qs[:, -1].numpy()) - ee[-1], axis=1)
        clear = min_clearance(scene, qs).min(1).values.numpy()
        label = "prior alone | | |" if k is None else f"{k} | {levels:.0%} | {step:g} | {w:g}"
        print(f"| {label} | {free:.0%} | {100 * np.median(shift):.1f} (max {100 * shift.max():.1f}) | "
              f"{100 * np.median(clear):.1f} | {dt:.1f} |")


def goal_sweep(prior, goal: np.ndarray, obs: torch.Tensor, sampler: str) -> None:
    """The goal's median and largest error over the samples for (K, levels, weight) variants."""
    print("| K | levels | weight | median goal error [cm] | max [cm] |\n|---|---|---|---|---|")
    for k, levels, w in ((1, 0.3, 1.0), (2, 0.3, 1.0), (4, 0.3, 1.0), (4, 0.6, 1.0), (1, 0.3, 4.0)):
        comp = constrain(prior, scene_constraints(prior, goal=goal, goal_tolerance=0.005, steps=k, levels=levels), [w])
        x = sample(comp, len(obs), obs=obs, sampler=sampler, generator=torch.Generator().manual_seed(1))
        qs = prior.representation.decode(x.double(), obs.double())
        err = np.linalg.norm(default_fk().ee(qs[:, -1].numpy()) - goal, axis=1)
        print(f"| {k} | {levels:.0%} | {w:g} | {100 * np.median(err):.2f} | {100 * err.max():.2f} |")


if __name__ == "__main__":
    main()
