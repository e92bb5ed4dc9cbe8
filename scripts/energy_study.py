"""Energy-parameterised policies on the FR3 data (issue 15, item 3): train them on a finished quick
reproduction's datasets with the same seeds and steps as its v-parameterised policies, then compare.

    python scripts/energy_study.py train RUN OUT SPEC [SPEC ...]   # energy policies, RUN's data, seeds, steps
    python scripts/energy_study.py eval  RUN OUT                   # samples + MMD-FK -> OUT/energy.json

``eval`` scores, at RUN's held-out initial states against RUN's ground truths (paired MMD-FK at the
paper's gamma, 95% bootstrap CI; jerk and duration ratios): each single policy (v from RUN and energy
from OUT, ddpm on the 50-level grid), and the Table I A·B product with the v policies (ddpm, ula) and
with the energy policies (ddpm, ula, mala, hmc; acceptance rates and ε-evaluations per sample).
Training cost per step: the ``elapsed_s`` of each run's log at its last step.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import torch

A, B, X = "reach+x|reach+y", "reach+x|reach-y", "reach+x"
SAMPLE_STEPS, SEED = 50, 0


def train(run: Path, out: Path, specs: list[str]) -> None:
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.study.layout import RunLayout

    layout = RunLayout(run)
    for spec in specs:
        cfg = json.loads((layout.policy(spec) / "stage.json").read_text())["config"]
        tc = TrainConfig(preset=cfg["preset"], steps=cfg["steps"], seed=cfg["seed"], device="cpu",
                         parameterisation="energy", loss=cfg["loss"])
        data = layout.root / "data" / layout.policy(spec).name
        train_policy(data, out / layout.policy(spec).name, tc, progress=False)
        print(f"trained energy {spec} -> {out / layout.policy(spec).name}", flush=True)


def _sample(comp, q0, sampler: str, **options):
    from motioncomp.sampling.samplers import sample

    stats: dict = {}
    x = sample(comp, len(q0), obs=torch.as_tensor(q0, dtype=torch.float32), sampler=sampler, steps=SAMPLE_STEPS,
               generator=torch.Generator().manual_seed(SEED), stats=stats, **options)
    return x, stats


def _score(name: str, sets: dict, table, ts, ref: str) -> dict:
    from motioncomp.metrics import smoothness_summary
    from motioncomp.study.measures import direction_summary

    sm = smoothness_summary(ts, sets[ref], max_duration_paths=20)
    return {"set": name, "reference": ref, "mmd": table(name, ref), "jerk_ratio": sm["jerk_ratio"],
            "duration_ratio": sm["duration_ratio"], "length_m": direction_summary(ts)["mean_length_m"]}


def evaluate(run: Path, out: Path) -> None:
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.metrics.table import MMDTable
    from motioncomp.sampling.composition import Composition
    from motioncomp.sampling.rollout import to_trajectory_set
    from motioncomp.study.layout import RunLayout
    from motioncomp.trajectories import load_trajectories

    layout = RunLayout(run)
    q0 = np.load(layout.initial_states())
    load = {"v": lambda s: load_policy(layout.policy(s), "cpu"),
            "energy": lambda s: load_policy(out / layout.policy(s).name, "cpu")}
    sets = {f"gt {s}": load_trajectories(layout.ground_truth(s, 0)) for s in (A, B, X)}
    sets["gt +X 2nd"] = load_trajectories(layout.ground_truth(X, 1))
    jobs = [(f"{kind} policy {s}", kind, [s], "ddpm", {}, f"gt {s}") for kind in ("v", "energy") for s in (A, B)]
    jobs += [(f"v product {smp}", "v", [A, B], smp, {}, f"gt {X}") for smp in ("ddpm", "ula")]
    jobs += [(f"energy product {smp}", "energy", [A, B], smp, {}, f"gt {X}") for smp in ("ddpm", "ula", "mala", "hmc")]
    stats = {}
    for name, kind, specs, smp, opts, _ in jobs:
        policies = [load[kind](s) for s in specs]
        comp = policies[0] if len(policies) == 1 else Composition(policies, [1.0] * len(policies), "product")
        x, st = _sample(comp, q0, smp, **opts)
        sets[name] = to_trajectory_set(x, q0, policies[0].representation, {})
        stats[name] = {k: v for k, v in st.items() if k in ("evals_per_sample", "acceptance")}
        if "step_factor_by_level" in st:
            stats[name]["smallest_step_factor"] = min(st["step_factor_by_level"].values())
        print(f"sampled {name}: {stats[name]}", flush=True)
    table = MMDTable(sets, n_boot=200, seed=SEED)
    rows = [_score(name, sets, table, sets[name], ref) | {"stats": stats[name]} for name, *_, ref in jobs]
    floor = table(f"gt {X}", "gt +X 2nd")
    from motioncomp.study.measures import direction_summary

    result = {"rows": rows, "floor_x": floor, "demo_length_m": direction_summary(sets[f"gt {X}"])["mean_length_m"]}
    (out / "energy.json").write_text(json.dumps(result, indent=1, default=float))
    for r in rows:
        m = r["mmd"]
        print(f"| {r['set']} | {m['value']:.4f} [{m['low']:.4f}, {m['high']:.4f}] | {100 * r['length_m']:.1f} | "
              f"{r['jerk_ratio']:.2f} | {r['duration_ratio']:.2f} | {r['stats']} |")
    print(f"floor +X {floor['value']:.4f} [{floor['low']:.4f}, {floor['high']:.4f}], demos {100 * result['demo_length_m']:.1f} cm")


if __name__ == "__main__":
    cmd, run, out = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    torch.set_num_threads(1)
    if cmd == "train":
        train(run, out, sys.argv[4:])
    else:
        evaluate(run, out)
