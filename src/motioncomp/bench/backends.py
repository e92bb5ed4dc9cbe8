"""``--backend auto`` measured: seconds of ``sample`` and ``compose`` (the library calls, not the process) under
torch in fp32, torch at the precision ``auto`` picks, and the backend ``auto`` picks, timed in turn.

The runs are cpu-preset policies trained for a few steps on synthetic moves (a network's speed does not depend on
what it learned); the first ``auto`` call exports and caches the ONNX model, and is the warm-up, not timed.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path
from typing import Sequence

from motioncomp.bench.common import interleaved_times

CHOICES = (("torch fp32", "torch", "fp32"), ("torch auto", "torch", "auto"), ("auto", "auto", "auto"))


def _runs(root: Path, k: int, steps: int = 2) -> list[Path]:
    """``k`` cpu-preset runs of ``steps`` training steps on synthetic moves, under ``root``."""
    from motioncomp.bench.training import _synthetic
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.trajectories import save_trajectories

    save_trajectories(root / "data", _synthetic(n=64))
    out = []
    for i in range(k):
        config = TrainConfig(preset="cpu", steps=steps, seed=i, device="cpu", warmup=1, val_every=10 * steps,
                             save_every=10 * steps)
        train_policy(root / "data", root / f"run{i}", config, progress=False)
        out.append(root / f"run{i}")
    return out


def bench_backends(batches: Sequence[int] = (1, 16, 250), experts: Sequence[int] = (1, 2), steps: int = 50,
                   repeats: int = 5) -> dict:
    """Median seconds of ddpm-``steps`` for each batch and number of composed experts under each of
    :data:`CHOICES`, the backend ``auto`` picked, and the speed-up of ``auto`` over torch at auto precision."""
    from motioncomp.commands.workflows import compose_policies

    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_backends_") as tmp:
        runs = _runs(Path(tmp), max(experts))
        for k in experts:
            for n in batches:
                def call(backend: str, precision: str, k=k, n=n):
                    return compose_policies(runs[:k], sampler="ddpm", n=n, steps=steps, device="cpu",
                                            precision=precision, backend=backend)

                t0 = time.perf_counter()
                picked = call("auto", "auto").meta.get("backend", "torch")  # warm-up; exports on first use
                warm = time.perf_counter() - t0
                times = interleaved_times({name: lambda b=b, p=p: call(b, p) for name, b, p in CHOICES}, repeats)
                med = {name: statistics.median(v) for name, v in times.items()}
                rows.append({"experts": k, "n": n, "steps": steps, "auto_picks": picked, "first_call_s": warm,
                             "median_s": med, "auto_speedup": med["torch auto"] / med["auto"]})
    return {"rows": rows, "repeats": repeats}


def main() -> None:
    """Command line: print the machine, then one JSON line per (experts, batch)."""
    import argparse
    import json

    import torch

    from motioncomp.bench.common import machine_info

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    print(json.dumps(machine_info()))
    for row in bench_backends(repeats=a.repeats)["rows"]:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
