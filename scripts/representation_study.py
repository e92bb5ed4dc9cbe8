"""Compare trajectory representations (issue 12, item 2): train one policy per representation on the
same reach+x demonstrations, sample at held-out initial states and measure against ground truth.

    python scripts/representation_study.py data  OUT_DIR                  # demos + ground truth
    python scripts/representation_study.py train OUT_DIR KIND [--steps N]  # delta_q, bspline:16, sine:16
    python scripts/representation_study.py eval  OUT_DIR KIND              # sample + metrics -> JSON
    python scripts/representation_study.py table OUT_DIR                  # the eval JSONs as markdown
    (KIND/LABEL, e.g. bspline:16/p2 with --patch 2, names a variant's run dir)

Demonstrations: 250 reach+x, seed 0, minus the ones whose largest |Δ³q| exceeds CHATTER (IK chatter).
Ground truth: 100 reach+x demonstrations drawn with seed 1 (so their q0 are held out of training),
the same filter; ``eval OUT gt2`` scores a second draw at the same q0 (seed 2), the noise floor.
Samples: DDPM (all T steps), one per ground-truth q0, seed 0.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

CHATTER = 0.02  # rad; clean demos' largest per-step |Δ³q| is below 3 mrad, chattering ones reach 0.39 rad
N_TIMED = 20


def make_data(out: Path) -> None:
    from motioncomp.data.generate import generate_demonstrations
    from motioncomp.trajectories import load_trajectories, save_trajectories

    for name, n, seed in (("train", 250, 0), ("gt", 100, 1)):
        ts = generate_demonstrations("reach+x", n, seed=seed, progress=False)
        keep = np.abs(np.diff(ts.q, 3, axis=1)).max(axis=(1, 2)) < CHATTER
        print(f"{name}: dropped chattering demos {np.flatnonzero(~keep).tolist()}")
        save_trajectories(out / name, ts.subset(keep))
    gt = load_trajectories(out / "gt")  # a second draw at the same q0: the noise floor of every metric
    save_trajectories(out / "gt2", generate_demonstrations("reach+x", len(gt), seed=2, q0=gt.q0, progress=False))


def run_dir(out: Path, kind: str) -> Path:
    return out / ("run_" + kind.replace(":", "_").replace("/", "_"))


def variant(preset: str, patch: int | None) -> str:
    """The name of ``preset`` with its patch size replaced by ``patch`` (registered for this process)."""
    from dataclasses import replace

    from motioncomp.model.presets import PRESETS

    if patch is None:
        return preset
    name = f"{preset}-p{patch}"
    PRESETS[name] = replace(PRESETS[preset], name=name, patch=patch)
    return name


def train(out: Path, kind: str, steps: int | None, preset: str, patch: int | None) -> None:
    from motioncomp.diffusion.train import TrainConfig, train_policy

    rep = kind.split("/")[0]  # KIND or KIND/LABEL: the label only names the run dir
    config = TrainConfig(preset=variant(preset, patch), steps=steps, threads=1, representation=rep)
    summary = train_policy(out / "train", run_dir(out, kind), config, progress=False)
    print(json.dumps(summary))
    (run_dir(out, kind) / "summary.json").write_text(json.dumps(summary))


def jerk(q: np.ndarray) -> np.ndarray:
    """Per trajectory: mean over steps of ||Δ³q|| (rad)."""
    return np.linalg.norm(np.diff(q, 3, axis=1), axis=-1).mean(axis=1)


def measures(ts, gt) -> dict:
    """The study's metrics of trajectory set ``ts`` against the ground truth ``gt`` (same q0, same order)."""
    from motioncomp.metrics.evaluate import evaluate_sets
    from motioncomp.robot.fr3 import joint_limits
    from motioncomp.robot.limits import fr3_limits
    from motioncomp.robot.timing import time_optimal_duration

    lim = fr3_limits()
    dur = lambda s: np.array([time_optimal_duration(p, lim) for p in s.q[:N_TIMED]])  # noqa: E731
    d = ts.ee[:, -1] - ts.ee[:, 0]
    off = np.linalg.norm(d[:, 1:], axis=-1) * 1e3
    lo, hi = joint_limits()
    return {
        "mmd_fk": evaluate_sets(ts, gt)["value"],
        "mmd_fk_g100": evaluate_sets(ts, gt, gamma=100.0)["value"],
        "jerk_mrad": float(jerk(ts.q).mean() * 1e3),
        "jerk_ratio": float(jerk(ts.q).mean() / jerk(gt.q).mean()),
        "duration_s": float(dur(ts).mean()),
        "duration_ratio": float(dur(ts).sum() / dur(gt).sum()),
        "offaxis_mm_median": float(np.median(off)),
        "offaxis_mm_p95": float(np.percentile(off, 95)),
        "reach_mm_median": float(np.median(d[:, 0]) * 1e3),
        "first_step_mrad_max": float(np.abs(ts.q[:, 1] - ts.q[:, 0]).max() * 1e3),
        "start_error_rad_max": float(np.abs(ts.q[:, 0] - gt.q[:, 0]).max()),
        "outside_limits": int(((ts.q < lo - 1e-9) | (ts.q > hi + 1e-9)).any(axis=(1, 2)).sum()),
    }


def evaluate(out: Path, kind: str) -> None:
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.sampling.rollout import sample_policy
    from motioncomp.trajectories import load_trajectories

    gt = load_trajectories(out / "gt")
    if kind == "gt2":
        res = measures(load_trajectories(out / "gt2"), gt)
    else:
        policy = load_policy(run_dir(out, kind))
        t0 = time.perf_counter()
        ts = sample_policy(policy, gt.q0, sampler="ddpm", seed=0)
        res = {"sample_s": time.perf_counter() - t0, **measures(ts, gt)}
        from motioncomp.model.dit import DiT1D

        res["mflop_per_sample"] = DiT1D(policy.model.config).flops_per_sample() / 1e6
        summary = run_dir(out, kind) / "summary.json"
        if summary.exists():
            res["train_s"] = json.loads(summary.read_text())["seconds"]
    res["kind"] = kind
    print(json.dumps(res, indent=1))
    (out / f"eval_{run_dir(out, kind).name[4:]}.json").write_text(json.dumps(res, indent=1))


COLUMNS = (("MMD-FK γ=1", "mmd_fk", "{:+.4f}"), ("MMD-FK γ=100", "mmd_fk_g100", "{:+.4f}"),
           ("jerk ×GT", "jerk_ratio", "{:.2f}"), ("duration ×GT", "duration_ratio", "{:.2f}"),
           ("off-axis end median / p95 [mm]", ("offaxis_mm_median", "offaxis_mm_p95"), "{:.1f} / {:.1f}"),
           ("reach [mm]", "reach_mm_median", "{:.0f}"), ("first step max [mrad]", "first_step_mrad_max", "{:.2f}"),
           ("outside limits", "outside_limits", "{}"), ("MFLOP / sample", "mflop_per_sample", "{:.1f}"),
           ("train [s]", "train_s", "{:.0f}"))


def table(out: Path) -> str:
    """The eval JSONs in ``out`` as one markdown table, a row each."""
    rows = [json.loads(p.read_text()) for p in sorted(out.glob("eval_*.json"))]
    lines = ["| representation | " + " | ".join(c[0] for c in COLUMNS) + " |", "|---" * (len(COLUMNS) + 1) + "|"]
    for r in rows:
        cells = []
        for _, key, fmt in COLUMNS:
            keys = key if isinstance(key, tuple) else (key,)
            cells.append(fmt.format(*(r[k] for k in keys)) if all(k in r for k in keys) else "–")
        lines.append(f"| {r['kind']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["data", "train", "eval", "table"])
    ap.add_argument("out", type=Path)
    ap.add_argument("kind", nargs="?", default="bspline")
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--preset", default="cpu")
    ap.add_argument("--patch", type=int, default=None, help="override the preset's patch size")
    a = ap.parse_args()
    import torch

    torch.set_num_threads(1)
    if a.what == "data":
        make_data(a.out)
    elif a.what == "train":
        train(a.out, a.kind, a.steps, a.preset, a.patch)
    elif a.what == "eval":
        evaluate(a.out, a.kind)
    else:
        print(table(a.out))


if __name__ == "__main__":
    main()
