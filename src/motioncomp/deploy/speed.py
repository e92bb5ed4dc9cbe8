"""ε-evaluations per second of a policy in torch and in ONNX Runtime, at a few batch sizes.

``python -m motioncomp.deploy.speed RUN ONNX_DIR [--threads N] [--repeats R]`` prints one JSON line
per (backend, batch): the median over ``repeats`` timed windows of batch × calls / seconds, each
window at least ``window_s`` long after warm-up calls, on the same random inputs for both backends.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path
from typing import Callable, Sequence

import torch

from motioncomp.deploy.onnx_export import example_inputs
from motioncomp.deploy.onnx_policy import OnnxPolicy
from motioncomp.diffusion.checkpoint import load_policy


def evals_per_second(eps: Callable[[], object], batch: int, repeats: int = 5, window_s: float = 1.0) -> list[float]:
    """ε-evaluations per second of ``eps()`` (one call evaluates ``batch``), one value per timed window."""
    for _ in range(3):
        eps()
    rates = []
    for _ in range(repeats):
        calls, start = 0, time.perf_counter()
        while (elapsed := time.perf_counter() - start) < window_s:
            eps()
            calls += 1
        rates.append(batch * calls / elapsed)
    return rates


def compare_backends(run_dir: Path, onnx_dir: Path, batches: Sequence[int] = (1, 16, 250), threads: int = 1,
                     repeats: int = 5, window_s: float = 1.0) -> list[dict]:
    """Median ε-evaluations/s of the run (torch) and of its ONNX export (onnxruntime) at each batch size."""
    torch.set_num_threads(threads)
    policies = {"torch": load_policy(Path(run_dir), "cpu"), "onnxruntime": OnnxPolicy(Path(onnx_dir), threads)}
    rows = []
    for batch in batches:
        x, t, q0 = example_inputs(policies["torch"], batch, seed=batch)
        for name, policy in policies.items():
            rates = evals_per_second(lambda: policy.eps(x, t, q0), batch, repeats, window_s)
            rows.append({"backend": name, "batch": batch, "threads": threads, "median_evals_per_s": statistics.median(rates),
                         "min": min(rates), "max": max(rates), "repeats": repeats})
    return rows


def main(argv: Sequence[str] | None = None) -> None:
    """Command line: print the machine, then one JSON line per (backend, batch)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path)
    p.add_argument("onnx_dir", type=Path)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--batches", default="1,16,250")
    a = p.parse_args(argv)
    print(json.dumps({"machine": platform.processor() or platform.machine(), "torch": torch.__version__}))
    for row in compare_backends(a.run, a.onnx_dir, [int(b) for b in a.batches.split(",")], a.threads, a.repeats):
        print(json.dumps(row))


if __name__ == "__main__":
    main()
