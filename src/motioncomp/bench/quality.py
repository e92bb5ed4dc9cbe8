"""Cheaper samplers against ddpm-100 on real policies: does the blend's MMD-FK to the spiral hold up?

The question: does ddim with 10 steps (or ula with few levels) give blend samples whose MMD-FK
to the ground-truth spiral lies within the bootstrap interval of ddpm-100's, at a tenth of the
evaluations? This reads the trained ``reach+x`` and ``circle-yz`` policies, the held-out initial
states and the ground truths of a finished ``motioncomp reproduce`` run (so it measures the
policies the report is about), blends the two policies 0.5 / 0.5 and samples at those states
with each sampler configuration (the same seed for all), counting network evaluations.

The run is read through a :class:`StudyRun` (the study's ``RunLayout``, handed in by the CLI):
this module names the specs it needs, never the run's folders.

Each row: seconds, ε-evaluations per policy, MMD-FK (paired, 95% bootstrap CI) to the full spiral
``reach+x&circle-yz`` and to the scaled superposition ``reach+x*0.5&circle-yz*0.5``, and whether
the value lies inside ddpm-100's interval. ``bf16`` rows run the networks under bf16 autocast.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Protocol

import numpy as np
import torch

from motioncomp.metrics.mmd import DEFAULT_GAMMA
from motioncomp.runtime.errors import MotioncompError

SPIRAL = "reach+x&circle-yz"
SCALED = "reach+x*0.5&circle-yz*0.5"
POLICIES = ("reach+x", "circle-yz")


class StudyRun(Protocol):
    """Where a finished study run keeps its policies, held-out initial states and ground truths."""

    root: Path

    def policy(self, spec: str) -> Path:
        """The run dir of the policy trained on ``spec``."""

    def ground_truth(self, spec: str, draw: int) -> Path:
        """The trajectory-set file of ``spec``'s ground truth at the held-out initial states."""

    def initial_states(self) -> Path:
        """The ``.npy`` file of the held-out initial states."""

# name -> (sampler, steps, ula options, precision)
CONFIGS: dict[str, tuple[str, int | None, dict, str]] = {
    "ddpm-100": ("ddpm", None, {}, "fp32"),
    "ddpm-100 bf16": ("ddpm", None, {}, "bf16"),
    "ddim-10": ("ddim", 10, {}, "fp32"),
    "ddim-10 bf16": ("ddim", 10, {}, "bf16"),
    "ddpm-10": ("ddpm", 10, {}, "fp32"),
    "ula-10 levels, K=2": ("ula", 10, {"mcmc_steps": 2}, "fp32"),
    "ula-10 levels, K=4": ("ula", 10, {"mcmc_steps": 4}, "fp32"),
    "ula-50 levels, K=4 (quick preset)": ("ula", 50, {"mcmc_steps": 4}, "fp32"),
    "ula defaults (100 levels, K=10)": ("ula", None, {}, "fp32"),
}


class CountingDenoiser:
    """Wraps a denoiser and counts its ``eps`` calls; everything else is forwarded."""

    def __init__(self, inner):
        self.inner, self.calls = inner, 0

    def eps(self, x, t, obs):
        """The wrapped denoiser's ε, counted."""
        self.calls += 1
        return self.inner.eps(x, t, obs)

    def __getattr__(self, name):
        return getattr(self.inner, name)


def _inputs(run: StudyRun) -> tuple[list[Path], Path, dict[str, Path]]:
    policies = [run.policy(p) for p in POLICIES]
    truths = {f"{g}/draw{d}": run.ground_truth(g, d) for g in (SPIRAL, SCALED) for d in (0, 1)}
    missing = [str(p) for p in [*policies, run.initial_states(), *truths.values()] if not p.exists()]
    if missing:
        raise MotioncompError(f"no finished reproduce run in {run.root} (missing {missing[0]})")
    return policies, run.initial_states(), truths


def draw_samples(run: StudyRun, configs: dict, seed: int = 0, log=print) -> tuple[dict, dict[str, dict]]:
    """The blend's samples at the run's held-out initial states for every sampler configuration of ``configs``
    (name -> (sampler, steps, options, precision)), beside the run's ground truths: (trajectory sets by name,
    rows of seconds and ε-evaluations by configuration name)."""
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.sampling.composition import Composition
    from motioncomp.sampling.rollout import to_trajectory_set
    from motioncomp.sampling.samplers import sample
    from motioncomp.trajectories import load_trajectories

    policy_dirs, q0_file, truths = _inputs(run)
    policies = [load_policy(d, "cpu") for d in policy_dirs]
    comp = Composition(policies, [0.5, 0.5], "blend")
    q0 = np.load(q0_file)
    obs = torch.as_tensor(q0, dtype=torch.float32)
    sets = {name: load_trajectories(path) for name, path in truths.items()}
    rows: dict[str, dict] = {}
    for name, (sampler, steps, options, precision) in configs.items():
        counter = CountingDenoiser(comp)
        t0 = time.perf_counter()
        x = sample(counter, len(q0), obs=obs, sampler=sampler, steps=steps, precision=precision,
                   generator=torch.Generator().manual_seed(seed), **options)
        seconds = time.perf_counter() - t0
        sets[name] = to_trajectory_set(x, q0, policies[0].representation, {})
        rows[name] = {"sampler": sampler, "steps": steps, "options": options, "precision": precision,
                      "seconds": seconds, "evaluations": counter.calls}
        log(f"[bench] quality {name}: {seconds:.1f} s, {counter.calls} evaluations")
    return sets, rows


def score_samples(sets: dict, rows: dict[str, dict], gamma: float = DEFAULT_GAMMA, n_boot: int = 200,
                  seed: int = 0) -> tuple[dict, dict[str, dict]]:
    """(noise floors, rows with MMD-FK at ``gamma`` to the spiral and the scaled superposition, and whether each
    lies inside ddpm-100's interval) for the samples of :func:`draw_samples`; ``rows`` is copied, not changed."""
    from motioncomp.metrics.table import MMDTable

    table = MMDTable(sets, gamma=gamma, n_boot=n_boot, seed=seed)
    floors = {g: table(f"{g}/draw0", f"{g}/draw1") for g in (SPIRAL, SCALED)}
    out = {name: {**row, "mmd_spiral": table(name, f"{SPIRAL}/draw0"), "mmd_scaled": table(name, f"{SCALED}/draw0")}
           for name, row in rows.items()}
    ref = out.get("ddpm-100")
    for row in out.values() if ref is not None else ():
        for key in ("mmd_spiral", "mmd_scaled"):
            row[f"{key}_within_ddpm100_ci"] = bool(ref[key]["low"] <= row[key]["value"] <= ref[key]["high"])
        row["evaluation_ratio"] = row["evaluations"] / ref["evaluations"]
    return floors, out


def bench_sampler_quality(run: StudyRun, configs: dict | None = None, seed: int = 0, n_boot: int = 200,
                          log=print) -> dict:
    """Rows per sampler configuration (see the module docstring) for the finished study run ``run``."""
    sets, rows = draw_samples(run, configs or CONFIGS, seed, log)
    floors, rows = score_samples(sets, rows, n_boot=n_boot, seed=seed)
    return {"run_dir": str(run.root), "n": len(sets[next(iter(rows))].q), "seed": seed, "n_boot": n_boot,
            "floors": floors, "rows": rows}


def quality_section(result: dict) -> str:
    """The BENCHMARKS.md paragraph and table for :func:`bench_sampler_quality`'s result (or why it was skipped)."""
    from motioncomp.bench.markdown import render_rows

    if "rows" not in result:
        return f"Sampler quality: skipped ({result['skipped']})."
    header = ("sampler", "evaluations per policy", "s", "MMD-FK to spiral", "in ddpm-100 CI",
              "MMD-FK to scaled superposition", "in ddpm-100 CI")
    return (f"Cheaper samplers against ddpm-100 (blend 0.5 reach+x / 0.5 circle-yz, the reproduce run's policies, "
            f"{result['n']} held-out initial states, seed {result['seed']}; MMD-FK paired, 95% bootstrap CI, "
            f"{result['n_boot']} replicates):\n\n" + render_rows(quality_rows(result), header=header))


def quality_rows(result: dict) -> list[tuple[str, ...]]:
    """Table rows for BENCHMARKS.md: config, evaluations, seconds, MMD-FK to spiral and scaled superposition."""
    cell = lambda m: f"{m['value']:.4f} [{m['low']:.4f}, {m['high']:.4f}]"  # noqa: E731
    yes = lambda b: "yes" if b else "**no**"  # noqa: E731
    out = []
    for name, r in result["rows"].items():
        out.append((name, f"{r['evaluations']} ({r.get('evaluation_ratio', 1):.2f}x)", f"{r['seconds']:.1f}",
                    cell(r["mmd_spiral"]), yes(r.get("mmd_spiral_within_ddpm100_ci", True)), cell(r["mmd_scaled"]),
                    yes(r.get("mmd_scaled_within_ddpm100_ci", True))))
    for g, m in result["floors"].items():
        out.append((f"noise floor ({g}, draw 0 vs 1)", "–", "–", cell(m) if g == SPIRAL else "–", "–",
                    cell(m) if g == SCALED else "–", "–"))
    return out
