"""Samplers on the paper's Table I product: MMD-FK to +X, reach length and smoothness against ε-evaluations.

Reads policies A (reach+x|reach+y) and B (reach+x|reach-y), the held-out initial states and the
+X ground truths of a finished ``motioncomp reproduce`` run (through a
:class:`~motioncomp.bench.quality.StudyRun`), samples the A·B product (weights 1, 1) at those
states with each configuration (one seed for all) and scores every set against +X: MMD-FK
(paired, 95% bootstrap CI) at the paper's γ, the mean final end-effector displacement against
the demonstrations', the jerk and duration ratios and the off-axis end point
(:func:`~motioncomp.metrics.smoothness_summary`), ε-evaluations of the composition per sample
(all SMC particles counted) and seconds.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from motioncomp.bench.quality import CountingDenoiser, StudyRun
from motioncomp.runtime.errors import MotioncompError

A, B, TARGET = "reach+x|reach+y", "reach+x|reach-y", "reach+x"
# name -> (sampler, levels of the grid (None: all T), options)
CONFIGS: dict[str, tuple[str, int | None, dict]] = {
    "ddpm-50 (quick preset)": ("ddpm", 50, {}),
    "ddpm-100": ("ddpm", None, {}),
    "ula-50, K=4 (quick preset)": ("ula", 50, {"mcmc_steps": 4}),
    "ula defaults (100 levels, K=10)": ("ula", None, {}),
    "uhmc-50": ("uhmc", 50, {}),
    "uhmc defaults (100 levels)": ("uhmc", None, {}),
    "smc-50": ("smc", 50, {}),
    "smc defaults (100 levels)": ("smc", None, {}),
    "smc-50, 4 particles": ("smc", 50, {"particles": 4}),
}


def _inputs(run: StudyRun) -> tuple[list, np.ndarray, dict]:
    from motioncomp.trajectories import load_trajectories

    paths = [run.policy(A), run.policy(B), run.initial_states(), run.ground_truth(TARGET, 0),
             run.ground_truth(TARGET, 1)]
    missing = [str(p) for p in paths if not p.exists()]
    if missing:
        raise MotioncompError(f"no finished reproduce run in {run.root} (missing {missing[0]})")
    truths = {"+X": load_trajectories(paths[3]), "+X (2nd draw)": load_trajectories(paths[4])}
    return paths[:2], np.load(paths[2]), truths


def _sample(comp, q0: np.ndarray, sampler: str, steps: int | None, options: dict, seed: int) -> tuple:
    from motioncomp.sampling.samplers import sample

    counter, stats = CountingDenoiser(comp), {}
    t0 = time.perf_counter()
    x = sample(counter, len(q0), obs=torch.as_tensor(q0, dtype=torch.float32), sampler=sampler, steps=steps,
               generator=torch.Generator().manual_seed(seed), stats=stats, **options)
    seconds = time.perf_counter() - t0
    return x, seconds, int(stats.get("evals_per_sample", counter.calls))


def _length(ts) -> float:
    from motioncomp.metrics.endpoint import final_displacement

    return float(np.linalg.norm(final_displacement(ts.ee_paths()), axis=1).mean())


def bench_table1_samplers(run: StudyRun, configs: dict | None = None, seed: int = 0, n_boot: int = 200,
                          log=print) -> dict:
    """One row per configuration (see the module docstring) on the finished study run ``run``."""
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.metrics import smoothness_summary
    from motioncomp.metrics.table import MMDTable
    from motioncomp.sampling.composition import Composition
    from motioncomp.sampling.rollout import to_trajectory_set

    policy_dirs, q0, sets = _inputs(run)
    policies = [load_policy(d, "cpu") for d in policy_dirs]
    comp = Composition(policies, [1.0, 1.0], "product")
    rows: dict[str, dict] = {}
    for name, (sampler, steps, options) in (configs or CONFIGS).items():
        x, seconds, evals = _sample(comp, q0, sampler, steps, options, seed)
        sets[name] = ts = to_trajectory_set(x, q0, policies[0].representation, {})
        sm = smoothness_summary(ts, sets["+X"], max_duration_paths=20, spec=TARGET)
        ep = sm["samples"]["endpoint"]
        rows[name] = {"sampler": sampler, "steps": steps, "options": options, "seconds": seconds,
                      "evals_per_sample": evals, "length_m": _length(ts), "jerk_ratio": sm["jerk_ratio"],
                      "duration_ratio": sm["duration_ratio"], "off_axis_median_m": ep["off_axis_median"],
                      "off_axis_p95_m": ep["off_axis_p95"]}
        log(f"[bench] table1 {name}: {seconds:.1f} s, {evals} evaluations per sample")
    table = MMDTable(sets, n_boot=n_boot, seed=seed)
    for name, row in rows.items():
        row["mmd_x"] = table(name, "+X")
    return {"run_dir": str(run.root), "n": int(len(q0)), "seed": seed, "n_boot": n_boot,
            "floor": table("+X", "+X (2nd draw)"), "demo_length_m": _length(sets["+X"]), "rows": rows}


def table1_section(result: dict) -> str:
    """The BENCHMARKS.md paragraph and table for :func:`bench_table1_samplers` (or why it was skipped)."""
    from motioncomp.bench.markdown import render_rows

    if "rows" not in result:
        return f"Samplers on the Table I product: skipped ({result['skipped']})."
    demo, floor = result["demo_length_m"], result["floor"]
    cell = lambda m: f"{m['value']:.4f} [{m['low']:.4f}, {m['high']:.4f}]"  # noqa: E731
    rows = [(name, str(r["evals_per_sample"]), f"{r['seconds']:.1f}", cell(r["mmd_x"]),
             f"{100 * r['length_m']:.1f} ({100 * (r['length_m'] / demo - 1):+.0f}%)", f"{r['jerk_ratio']:.2f}",
             f"{r['duration_ratio']:.2f}", f"{1e3 * r['off_axis_median_m']:.1f} / {1e3 * r['off_axis_p95_m']:.1f}")
            for name, r in result["rows"].items()]
    header = ("sampler", "ε-evaluations per sample", "s", "MMD-FK to +X", "mean reach [cm] (vs demos)",
              "jerk ratio", "duration ratio", "off-axis end median / p95 [mm]")
    return (f"Samplers on the Table I A·B product (the reproduce run's policies, {result['n']} held-out initial "
            f"states, seed {result['seed']}; MMD-FK paired, 95% bootstrap CI; +X demonstrations reach "
            f"{100 * demo:.1f} cm; noise floor of MMD-FK to +X {cell(floor)}):\n\n" + render_rows(rows, header=header))
