"""How long a weight-slider move takes to give drawable samples: the number behind the explorer's < 1 s target."""

from __future__ import annotations

import statistics
import time

import numpy as np

from motioncomp.explore.engine import Engine, Request
from motioncomp.explore.scene import path_segments


def slider_latency(engine: Engine, n: int = 16, steps: int = 10, repeats: int = 7, threads: int | None = None) -> dict:
    """Median (and min/max) seconds from a new weight to line segments ready to send, over ``repeats`` moves.

    Each move changes only the first weight, as a slider does, so the parents' samples are reused
    (they are sampled once, in the warm-up move). ``threads`` sets torch's CPU threads for the
    measurement (``None`` leaves them).
    """
    import torch

    old = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        k = len(engine.policies)
        engine.compose(Request(weights=(1.0,) * k, n=n, steps=steps))  # warm-up; samples the parents
        times = []
        for w in np.linspace(0.1, 0.9, repeats):
            t0 = time.perf_counter()
            r = engine.compose(Request(weights=(float(w),) + (1.0,) * (k - 1), n=n, steps=steps))
            path_segments(r.composed.ee), [path_segments(p.ee) for p in r.parents]
            times.append(time.perf_counter() - t0)
    finally:
        torch.set_num_threads(old)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times), "repeats": repeats,
            "n": n, "steps": steps, "policies": k, "threads": threads or old}
