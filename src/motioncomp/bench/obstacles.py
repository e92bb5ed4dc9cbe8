"""Seconds per sample of each constrained-sampling method of the obstacle study, in 4-obstacle scenes.

A policy of the ``cpu`` preset with random weights (the cost depends on the architecture, not the weights),
B-spline x, 64-step trajectories, ``n`` rows each with its own scene (the study's per-row cost,
:class:`~motioncomp.constraints.sceneset.SceneSetCost`): 4 obstacles around the home pose's end effector plus a
table. Methods as in :mod:`motioncomp.constraints.methods`; the variants are interleaved, median of ``repeats``.

    python -m motioncomp.bench.obstacles [--n 16] [--repeats 3]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from motioncomp.bench.sampling import random_policies
from motioncomp.constraints import methods as m
from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.workspace import random_initial_states
from motioncomp.scene.shapes import Box, Scene, Sphere

STEPS = 50  # levels of the reverse chain, as in the quick preset


def scenes_for(n: int, seed: int = 0) -> list[Scene]:
    """``n`` scenes of 2 spheres and 2 boxes 25-45 cm in front of and above the base, and a table at z = 0."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        c = rng.uniform((0.35, -0.3, 0.3), (0.55, 0.3, 0.6), (4, 3))
        out.append(Scene((Sphere(tuple(c[0]), 0.05), Sphere(tuple(c[1]), 0.04),
                          Box(tuple(c[2]), (0.03, 0.04, 0.05)), Box(tuple(c[3]), (0.05, 0.03, 0.02))), 0.0))
    return out


def bench_obstacle_methods(n: int = 16, repeats: int = 3, preset: str = "cpu") -> dict:
    """Median seconds per sample and evaluations per sample of each method; ratio to the raw skill."""
    (policy,) = random_policies(1, preset, horizon=64, kind="bspline")
    q0 = random_initial_states(n, np.random.default_rng(0))
    q0[0] = home_qpos()
    scenes = scenes_for(n)
    gen = lambda: torch.Generator().manual_seed(0)  # noqa: E731
    runs = {
        "raw (ddpm)": lambda: m.raw(policy, q0, gen(), steps=STEPS),
        "ula, no constraint": lambda: m.raw(policy, q0, gen(), "ula", STEPS, {"mcmc_steps": 4}),
        "mpd (ddim 15, last 25%, 4 inner)": lambda: m.mpd_guidance(policy, scenes, q0, gen()),
        "ours ula": lambda: m.constrained(policy, scenes, q0, gen(), "ula", STEPS, {"mcmc_steps": 4}),
        "ours uhmc": lambda: m.constrained(policy, scenes, q0, gen(), "uhmc", STEPS),
        "ours smc (4 particles)": lambda: m.constrained(policy, scenes, q0, gen(), "smc", STEPS, {"particles": 4}),
    }
    times, evals = {k: [] for k in runs}, {}
    raw_x = None
    for _ in range(repeats):
        for k, fn in runs.items():
            r = fn()
            times[k].append(r.seconds / n)
            evals[k] = (r.eps_evals, r.cost_evals)
            raw_x = r.x if k.startswith("raw") else raw_x
        r = m.trajectory_optimisation(policy.representation, raw_x, scenes, q0)
        times.setdefault("trajopt (50 steps from raw)", []).append(r.seconds / n)
        evals["trajopt (50 steps from raw)"] = (r.eps_evals, r.cost_evals)
    base = float(np.median(times["raw (ddpm)"]))
    return {"n": n, "repeats": repeats, "steps": STEPS, "methods": {
        k: {"s_per_sample": float(np.median(v)), "vs_raw": float(np.median(v)) / base, "eps_evals": evals[k][0],
            "cost_evals": evals[k][1]} for k, v in times.items()}}


def rows(result: dict) -> list[str]:
    """Markdown rows: method, ms per sample, ratio to raw, ε-evaluations and cost evaluations per sample."""
    return [f"| {k} | {1e3 * v['s_per_sample']:.1f} | {v['vs_raw']:.2f}x | {v['eps_evals']:.0f} | {v['cost_evals']:.0f} |"
            for k, v in result["methods"].items()]


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=16)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    torch.set_num_threads(1)
    print("| method | ms per sample | vs raw | ε-evals / sample | cost evals / sample |\n|---|---|---|---|---|")
    print("\n".join(rows(bench_obstacle_methods(a.n, a.repeats))))


if __name__ == "__main__":
    main()
