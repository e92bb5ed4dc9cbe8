"""Training throughput: samples/s and achieved GFLOP/s of a preset, against a matmul peak measured in the same run."""

from __future__ import annotations

import json
import os
import statistics
import tempfile
from pathlib import Path

import numpy as np
import torch

from motioncomp.bench.common import matmul_peak_gflops
from motioncomp.trajectories import TrajectorySet, save_trajectories


def _synthetic(n: int = 250, horizon: int = 64, seed: int = 0) -> TrajectorySet:
    """Smooth joint moves from random starts near home; throughput does not depend on the data's content."""
    from motioncomp.robot.fr3 import home_qpos, joint_limits

    rng = np.random.default_rng(seed)
    q0 = home_qpos() + 0.1 * rng.standard_normal((n, 7))
    s = np.linspace(0, 1, horizon + 1)
    d = 0.4 * rng.standard_normal((n, 1, 7))
    q = q0[:, None] + d * (10 * s**3 - 15 * s**4 + 6 * s**5)[None, :, None]
    return TrajectorySet(q=np.clip(q, *joint_limits()), meta={"spec": "synthetic"})  # training data lies within them


def bench_training(preset: str = "cpu", window: int = 20, repeats: int = 5, batch_size: int | None = None,
                   threads: int | None = None, horizon: int = 64) -> dict:
    """Throughput of ``train_policy`` for ``preset`` on CPU: median over ``repeats`` windows of ``window`` steps
    after one warm-up window (timed from the loss log, so checkpoint writes are excluded).

    Returns samples/s, steps/s, achieved GFLOP/s (training ≈ 3x the forward FLOPs), the matmul
    peak measured in the same run with the same threads, and the projected time of the preset's
    full training. On a shared machine the numbers depend on the load; ``load_avg`` records it.
    """
    from motioncomp.diffusion.checkpoint import read_config
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.diffusion.train_presets import get_train_preset
    from motioncomp.model.dit import DiT1D

    p = get_train_preset(preset)
    steps = window * (repeats + 1)
    old_threads = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        peak = matmul_peak_gflops()["gflops"]
        with tempfile.TemporaryDirectory(prefix="bench_training_") as tmp:
            save_trajectories(Path(tmp) / "data", _synthetic(horizon=horizon))
            config = TrainConfig(preset=preset, steps=steps, batch_size=batch_size, device="cpu", log_every=window,
                                 val_every=10 * steps, save_every=10 * steps, warmup=steps)
            train_policy(Path(tmp) / "data", Path(tmp) / "run", config, progress=False)
            log = [json.loads(line) for line in (Path(tmp) / "run" / "log.jsonl").read_text().splitlines()]
            rows = read_config(Path(tmp) / "run")["model"]["horizon"]  # what the network sees, not the trajectory's L
        peak = max(peak, matmul_peak_gflops()["gflops"])  # before and after: the load may change
        used_threads = torch.get_num_threads()
    finally:
        torch.set_num_threads(old_threads)
    elapsed = [r["elapsed_s"] for r in log]
    windows = [b - a for a, b in zip(elapsed, elapsed[1:])]  # drops the first (warm-up) window
    B = batch_size or p.batch_size
    sec_per_step = statistics.median(windows) / window
    flops = DiT1D(p.model.model_config(rows, 7)).flops_per_sample()
    samples_per_s = B / sec_per_step
    gflops = 3 * flops * samples_per_s / 1e9
    full = p.steps * sec_per_step
    return {
        "preset": preset, "batch_size": B, "threads": used_threads, "steps_per_s": 1 / sec_per_step,
        "samples_per_s": samples_per_s, "train_gflops": gflops, "matmul_peak_gflops": peak,
        "fraction_of_peak": gflops / peak, "forward_mflops_per_sample": flops / 1e6, "rows": rows,
        "preset_steps": p.steps, "projected_train_s": full, "within_5_min": full <= 300,
        "window_s": windows, "load_avg": os.getloadavg()[0],
    }
