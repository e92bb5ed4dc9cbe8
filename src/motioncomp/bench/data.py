"""Benchmarks of the demonstration generator: IK step cost, generation speed, rejection rates.

Plain functions returning dicts; ``motioncomp bench`` collects them. Timings are medians over
``repeats`` runs after one warm-up run (the warm-up also loads and caches the FR3 model).
"""

from __future__ import annotations

import numpy as np

from motioncomp.bench.common import median_time

from motioncomp.data.generate import generate_demonstrations
from motioncomp.data.primitives import primitive_names

GENERATE_TARGET_S = 10.0  # target: 250 demonstrations of L = 64 in under 10 s on 2 cores


def _median_time(fn, repeats: int) -> tuple[float, list[float]]:
    t = median_time(fn, repeats=repeats, warmup=1)  # the warm-up also loads the FR3 model
    return t["median_s"], t["times"]


def bench_ik_step(steps: int = 2000, repeats: int = 5) -> dict:
    """Median wall time of one differential-IK control step (mink ``solve_ik``, daqp) in ms."""
    from motioncomp.robot.fr3 import home_qpos
    from motioncomp.robot.ik import DiffIK

    ik = DiffIK()
    q0 = home_qpos()
    p0, _ = ik.pose(q0)
    s = np.arange(1, steps + 1) / steps
    path = p0 + 0.1 * np.sin(2 * np.pi * s)[:, None] * np.array([0.0, 1.0, 0.0])  # 10 cm side to side
    med, times = _median_time(lambda: ik.track(q0, path), repeats)
    return {"name": "ik_step", "ms_per_step": 1e3 * med / steps, "steps": steps,
            "runs_ms_per_step": [1e3 * t / steps for t in times]}


def bench_generate(n: int = 250, horizon: int = 64, spec: str = "reach+x", workers: int = 1, repeats: int = 3) -> dict:
    """Median wall time to generate ``n`` demonstrations; target < 10 s for 250 of L = 64."""
    med, times = _median_time(
        lambda: generate_demonstrations(spec, n, seed=0, horizon=horizon, progress=False, workers=workers), repeats
    )
    return {"name": "generate", "spec": spec, "n": n, "L": horizon, "workers": workers, "median_s": med,
            "runs_s": times, "target_s": GENERATE_TARGET_S, "meets_target": bool(med < GENERATE_TARGET_S)}


def bench_rejection_rates(n: int = 100, seed: int = 0, specs: list[str] | None = None, workers: int = 2) -> dict:
    """Rejection rate and tracking-error stats per primitive (default: every primitive name)."""
    specs = primitive_names() if specs is None else specs
    rows = {}
    for spec in specs:
        meta = generate_demonstrations(spec, n, seed=seed, progress=False, workers=workers).meta
        rows[spec] = {"rejection_rate": meta["rejections"]["rate"], "rejections": meta["rejections"]["count"],
                      "max_error_mm": 1e3 * meta["tracking_error_m"]["max"],
                      "p95_error_mm": 1e3 * meta["tracking_error_m"]["p95"]}
    worst = max(rows, key=lambda k: rows[k]["rejection_rate"])
    return {"name": "rejection_rates", "n": n, "per_spec": rows, "worst": worst,
            "worst_rate": rows[worst]["rejection_rate"],
            "all_below_20pct": all(r["rejection_rate"] < 0.2 for r in rows.values())}
