"""Issue 3's quality bar, end to end: generate -> train (cpu preset) -> sample -> MMD-FK, as a markdown table.

For each spec: 250 demonstrations (seed 0), a policy trained on the training split, samples at
the initial states of the held-out demonstrations (each repeated ``--repeats`` times) and, as
the paired noise floor, fresh demonstrations at exactly those initial states (seed 1). The bar:
MMD-FK(samples, held-out) <= floor + 0.5 * MMD-FK(reach+x demos, circle-yz demos). For mixtures,
the share of each mode (by the end-effector's final displacement) must lie in 40-60%.

    python scripts/quality_bar.py --out runs/quality [--steps N] [--sampler ddpm]

Heavy (three trainings); datasets and runs already in --out are reused.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from motioncomp.data.generate import generate_demonstrations
from motioncomp.diffusion.checkpoint import load_policy, read_config
from motioncomp.diffusion.train import TrainConfig, train_policy
from motioncomp.metrics.mmd import mmd_fk
from motioncomp.robot.fr3 import joint_limits
from motioncomp.sampling.obs import held_out
from motioncomp.sampling.rollout import sample_policy
from motioncomp.trajectories import TrajectorySet, load_trajectories, save_trajectories

SPECS = ("reach+x", "circle-yz", "reach+x|reach+y")


def dataset(root: Path, spec: str, n: int, seed: int = 0) -> Path:
    path = root / "data" / spec.replace("|", "_or_")
    if not (path / "episodes.npz").exists():
        save_trajectories(path, generate_demonstrations(spec, n, seed=seed, progress=False))
    return path


def trained(root: Path, spec: str, data: Path, config: TrainConfig) -> tuple[Path, float | None]:
    run = root / "runs" / spec.replace("|", "_or_")
    steps = config.resolved().steps
    if (run / "config.json").exists() and read_config(run).get("step") == steps:
        return run, None
    t0 = time.perf_counter()
    summary = train_policy(data, run, config, resume=(run / "train_state.pt").exists(), progress=False)
    print(f"  trained {spec}: {summary}")
    return run, time.perf_counter() - t0


def outside_limits(q: np.ndarray) -> float:
    lo, hi = joint_limits()
    return float(((q < lo) | (q > hi)).any(axis=(1, 2)).mean())


def mean_abs_jerk(q: np.ndarray, dt: float) -> float:
    """Mean |d^3 q / dt^3| over joints and steps, rad/s^3."""
    return float(np.abs(np.diff(q, 3, axis=1)).mean() / dt**3)


def mode_shares(ts: TrajectorySet) -> tuple[float, float]:
    """Share of trajectories whose final ee displacement is mostly along x (vs y)."""
    d = ts.ee[:, -1] - ts.ee[:, 0]
    along_x = np.abs(d[:, 0]) > np.abs(d[:, 1])
    return float(along_x.mean()), float(1 - along_x.mean())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs/quality"))
    ap.add_argument("--preset", default="cpu")
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--threads", type=int, default=None, help="torch CPU threads for training (default: all)")
    ap.add_argument("--sampler", default="ddpm")
    ap.add_argument("--sample-steps", type=int, default=None)
    ap.add_argument("--repeats", type=int, default=8, help="samples and floor draws per held-out q0")
    ap.add_argument("--n", type=int, default=250)
    ap.add_argument("--specs", default=",".join(SPECS))
    args = ap.parse_args()
    root, t_start = args.out, time.perf_counter()
    config = TrainConfig(preset=args.preset, steps=args.steps, threads=args.threads)
    specs = args.specs.split(",")

    reach = load_trajectories(dataset(root, "reach+x", args.n))
    circle = load_trajectories(dataset(root, "circle-yz", args.n))
    half_ref = 0.5 * mmd_fk(reach.q, circle.q)
    rows, results = [], {}
    header = ("| spec | MMD-FK(samples, held-out) | floor | bar | met | modes x / y | outside limits "
              "| jerk samples / demos (rad/s^3) | train |\n|---|---|---|---|---|---|---|---|---|")
    print(header, flush=True)
    for spec in specs:
        data = dataset(root, spec, args.n)
        demos = load_trajectories(data)
        run, train_s = trained(root, spec, data, config)
        val = held_out(data)
        q0 = np.repeat(val.q0, args.repeats, axis=0)
        policy = load_policy(run)
        t0 = time.perf_counter()
        samples = sample_policy(policy, q0, sampler=args.sampler, steps=args.sample_steps, seed=0)
        sample_s = time.perf_counter() - t0
        floor_set = generate_demonstrations(spec, seed=1, q0=q0, progress=False)
        mmd = mmd_fk(samples.q, val.q)
        floor = mmd_fk(floor_set.q, val.q)
        dt = float(demos.meta.get("dt", 0.05))
        r = {
            "spec": spec, "mmd_fk": mmd, "floor": floor, "bar": floor + half_ref, "met": mmd <= floor + half_ref,
            "outside_limits": outside_limits(samples.q), "jerk_samples": mean_abs_jerk(samples.q, dt),
            "jerk_demos": mean_abs_jerk(demos.q, dt), "train_s": train_s, "sample_s": sample_s,
            "n_samples": len(samples), "n_heldout": len(val), "step": policy.config.get("step"),
            "ee_move_samples_m": float(np.linalg.norm(samples.ee[:, -1] - samples.ee[:, 0], axis=1).mean()),
            "ee_move_floor_m": float(np.linalg.norm(floor_set.ee[:, -1] - floor_set.ee[:, 0], axis=1).mean()),
        }
        if "|" in spec:
            r["mode_x"], r["mode_y"] = mode_shares(samples)
            r["modes_met"] = 0.4 <= r["mode_x"] <= 0.6
        results[spec] = r
        modes = f"{r['mode_x']:.0%} / {r['mode_y']:.0%}" if "|" in spec else "-"
        name = spec.replace("|", "\\|")
        rows.append(f"| {name} | {mmd:.4f} | {floor:.4f} | {r['bar']:.4f} | {'yes' if r['met'] else 'NO'} | {modes} "
                    f"| {r['outside_limits']:.1%} | {r['jerk_samples']:.3g} / {r['jerk_demos']:.3g} "
                    f"| {'reused' if train_s is None else f'{train_s:.0f} s'} |")
        print(rows[-1], flush=True)
    total = time.perf_counter() - t_start
    print(f"\nMMD-FK, paired protocol (samples and floor at the held-out q0, x{args.repeats} each); "
          f"0.5 * MMD-FK(reach+x, circle-yz) = {half_ref:.4f}; sampler {args.sampler}, preset {args.preset}\n")
    print(header)
    print("\n".join(rows))
    print(f"\ntotal {total:.0f} s")
    (root / "quality_bar.json").write_text(json.dumps({"half_ref": half_ref, "results": results, "total_s": total},
                                                      indent=2))


if __name__ == "__main__":
    main()
