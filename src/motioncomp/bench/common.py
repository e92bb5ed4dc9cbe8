"""Shared benchmark machinery: medians of repeated timings and the matmul peak (machine facts: runtime.device)."""

from __future__ import annotations

import statistics
import time
from typing import Callable

import torch

from motioncomp.runtime.device import machine_info  # noqa: F401  (bench modules read it from here)
from motioncomp.runtime.precision import cpu_capability, native_bf16


def median_time(fn: Callable[[], object], repeats: int = 5, warmup: int | Callable[[], object] = 1,
                clock: Callable[[], float] = time.perf_counter) -> dict:
    """Run ``fn`` ``warmup`` times (or call ``warmup`` once), then time ``repeats`` calls on ``clock``
    (wall time by default; ``time.process_time``: this process's CPU seconds, all its threads together).

    Returns ``median_s``, ``min_s``, ``max_s``, ``repeats`` and the individual ``times``.
    """
    if callable(warmup):
        warmup()
    else:
        for _ in range(warmup):
            fn()
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times), "repeats": repeats,
            "times": times}


def interleaved_times(fns: dict[str, Callable[[], object]], repeats: int) -> dict[str, list[float]]:
    """Seconds of each call of ``fns``, timed in turn within each of ``repeats`` rounds (no warm-up).

    Interleaving makes drifting load on shared cores hit every candidate alike, so ratios of their
    medians mean something even when the absolute times drift.
    """
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    return times


def matmul_peak_gflops(n: int = 1024, repeats: int = 7, device: str | torch.device = "cpu",
                       clock: Callable[[], float] = time.perf_counter) -> dict:
    """Achieved fp32 GFLOP/s of an n x n matmul on ``device``: the ceiling for training ratios; with the CPU
    capability torch reports (its kernels' instruction set) and whether the device has native bf16.
    ``clock``: as :func:`median_time` (CPU seconds are only meaningful on the CPU)."""
    device = torch.device(device)
    a = torch.randn(n, n, device=device)
    b = torch.randn(n, n, device=device)
    sync = torch.cuda.synchronize if device.type == "cuda" else (lambda: None)

    def run():
        for _ in range(4):
            a @ b
        sync()

    t = median_time(run, repeats=repeats, warmup=2, clock=clock)
    flops = 4 * 2 * n**3
    return {"gflops": flops / t["median_s"] / 1e9, "n": n, "threads": torch.get_num_threads(),
            "cpu_capability": cpu_capability(), "native_bf16": native_bf16(device), **t}
