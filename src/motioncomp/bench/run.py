"""``motioncomp bench``: every speed measurement of the project in one run, written to its block of BENCHMARKS.md.

Sections: the fp32 matmul peak (the ceiling for the training ratio), FK and IK, training,
sampling and composition, MMD-FK, the samplers' errors on analytic products
(:mod:`~motioncomp.bench.products`), and the end-to-end ``reproduce`` timings read from the last
run's ``results.json`` (not rerun); on that run's policies, cheaper samplers on a blend
(:mod:`~motioncomp.bench.quality`), every sampler on the Table I product
(:mod:`~motioncomp.bench.table1_samplers`) and fitting weights to few demonstrations (:mod:`~motioncomp.bench.fit`).
``quick`` shrinks sizes and repeats for a look in minutes. The block of BENCHMARKS.md that a run writes:
:mod:`~motioncomp.bench.summary`.
"""

from __future__ import annotations

import datetime
import json
import statistics
import time
from pathlib import Path

import torch

from motioncomp.bench.common import interleaved_times, machine_info, matmul_peak_gflops
from motioncomp.bench.levels import LEVELS
from motioncomp.bench.quality import StudyRun
from motioncomp.diffusion.representation import DEFAULT_KIND, KIND
from motioncomp.runtime.precision import resolve_precision

COMPOSED_250_TARGET_S = 8.0
COMPOSED_LEVELS_TARGET_S = 3.0
EVAL_RATIO_TARGET = 1.15
TRAIN_PEAK_TARGET = 0.45
REPRODUCE_TARGET_S = 15 * 60  # the quick preset, wall, from an empty run directory
RUNS_FILE = "runs.jsonl"  # study.layout.RUNS_FILE: the bench reads a run's files without importing the study


def bench_composed_250(n: int = 250, preset: str = "cpu", repeats: int = 3, device: str = "cpu",
                       peak_gflops: float | None = None, kind: str = KIND) -> dict:
    """Seconds for ``n`` composed trajectories of 2 policies with ddpm-100 (target: 250 in < 8 s), with the
    networks in fp32 and in bf16 (autocast), timed alternately, and what ``--precision auto`` picks here; plus
    the fp32 FLOP floor at ``peak_gflops``.
    ``kind``: the policies' representation (delta_q, 64 rows, is what the target was set on)."""
    from motioncomp.bench.sampling import random_policies
    from motioncomp.sampling.composition import Composition
    from motioncomp.sampling.samplers import sample

    policies = random_policies(2, preset, device=device, kind=kind)
    comp = Composition(policies, [0.5, 0.5], "blend")
    obs = torch.zeros(n, 7, device=device)
    fns = {precision: lambda precision=precision: sample(comp, n, obs=obs, generator=torch.Generator().manual_seed(0),
                                                         precision=precision) for precision in ("fp32", "bf16")}
    sample(comp, n, obs=obs, sampler="ddim", steps=4, generator=torch.Generator().manual_seed(0))  # warm-up
    times = interleaved_times(fns, repeats)
    flops = n * comp.schedule.T * 2 * policies[0].model.flops_per_sample()
    out = {"n": n, "representation": kind, "rows": policies[0].event_shape[0], "target_s": COMPOSED_250_TARGET_S,
           "times": times, "flops": flops,
           "median_s": statistics.median(times["fp32"]), "bf16_median_s": statistics.median(times["bf16"]),
           "auto_precision": resolve_precision("auto", device)}
    if peak_gflops:
        out["fp32_flop_floor_s"] = flops / (peak_gflops * 1e9)
    return out


def reproduce_timings(results_file: Path) -> dict | None:
    """Per-stage seconds recorded by the last ``motioncomp reproduce`` in its ``results_file``, if any, and the wall
    time of the last whole run of every experiment from an empty run directory (``runs.jsonl`` beside it)."""
    path = Path(results_file)
    if not path.is_file():
        return None
    meta = json.loads(path.read_text()).get("meta", {})
    out = {"preset": meta.get("preset"), "timings": meta.get("timings", {}), "total_s": meta.get("total_s")}
    runs = path.parent / RUNS_FILE
    lines = [json.loads(line) for line in runs.read_text().splitlines() if line.strip()] if runs.is_file() else []
    whole = [r for r in lines if r.get("whole") and r.get("reused") == 0 and r.get("preset") == out["preset"]]
    if whole:
        out["wall_s"] = whole[-1]["wall_s"]
    return out


def run_benchmarks(quick: bool = False, device: str = "cpu", reproduce: StudyRun | None = None,
                   results_file: Path | None = None, log=print, levels: tuple[int, ...] = LEVELS) -> dict:
    """Run every benchmark; returns a JSON-able dict (see the module docstring).

    ``reproduce`` locates the files of the last ``motioncomp reproduce`` run (the quality section
    reads its policies) and ``results_file`` is that run's ``results.json`` (its stage timings);
    without them those sections are skipped. ``levels``: the K of the ddpm-K / ddim-K rows
    (:mod:`~motioncomp.bench.levels`).
    """
    from motioncomp.bench.data import bench_generate
    from motioncomp.bench.levels import bench_composed_levels, bench_levels_quality, levels_target
    from motioncomp.bench.metrics import bench_fk, bench_mmd
    from motioncomp.bench.obstacles import bench_obstacle_methods
    from motioncomp.bench.products import CONFIGS, QUICK_CONFIGS, bench_products
    from motioncomp.bench.backends import bench_backends
    from motioncomp.bench.sampling import bench_eval_cost, bench_sampling
    from motioncomp.bench.training import bench_training

    reps = 3 if quick else 5
    out: dict = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "quick": quick,
                 "machine": machine_info(), "device": device}
    steps = [
        ("peak", lambda: matmul_peak_gflops(device=device)),
        ("fk", lambda: bench_fk(repeats=reps)),
        ("generate", lambda: bench_generate(n=250, repeats=2 if quick else 3)),
        ("mmd", lambda: bench_mmd(repeats=reps)),
        ("training_cpu", lambda: bench_training("cpu", repeats=reps)),
        ("eval_cost", lambda: bench_eval_cost(n=100, device=device, repeats=9 if quick else 15)),
        ("composed_250", lambda: bench_composed_250(repeats=reps, device=device,
                                                    peak_gflops=out["peak"]["gflops"])),
        ("composed_250_default", lambda: bench_composed_250(repeats=reps, device=device, kind=DEFAULT_KIND,
                                                            peak_gflops=out["peak"]["gflops"])),
        ("composed_levels", lambda: bench_composed_levels(levels=levels, repeats=reps, device=device)),
        ("sampling", lambda: bench_sampling(n=50 if quick else 100, device=device, repeats=2 if quick else 3,
                                            experts=(1, 2) if quick else (1, 2, 3))),
        ("backends", lambda: bench_backends(repeats=3 if quick else 15)),
        ("obstacle_methods", lambda: bench_obstacle_methods(n=8 if quick else 16, repeats=1 if quick else 3)),
        ("products", lambda: bench_products(n=4000 if quick else 20000, seeds=(0,) if quick else (0, 1),
                                            configs=QUICK_CONFIGS if quick else CONFIGS, log=log)),
    ]
    if device != "cpu" and torch.cuda.is_available():
        steps.append(("training_paper", lambda: bench_training("paper", repeats=reps)))
    for name, fn in steps:
        t0 = time.perf_counter()
        log(f"[bench] {name} ...")
        out[name] = fn()
        log(f"[bench] {name} done in {time.perf_counter() - t0:.1f} s")
        if name == "peak":
            p = out["peak"]
            log(f"[bench] fp32 matmul peak {p['gflops']:.1f} GFLOP/s ({p['threads']} threads), torch CPU capability "
                f"{p.get('cpu_capability', '?')}, native bf16: {'yes' if p.get('native_bf16') else 'no'}")
    out["reproduce"] = reproduce_timings(results_file) if results_file is not None else None
    from motioncomp.bench.quality import bench_sampler_quality
    from motioncomp.bench.table1_samplers import bench_table1_samplers

    out["quality"] = _from_run("quality (cheaper samplers vs ddpm-100 on the reproduce run's policies)",
                               bench_sampler_quality, reproduce, log)
    out["table1_samplers"] = _from_run("samplers on the Table I product", bench_table1_samplers, reproduce, log)
    from motioncomp.bench.fit import bench_fit

    out["fit"] = _from_run("fit (weights to 5 demonstrations, 2 and 3 policies, with and without DSE)", bench_fit,
                           reproduce, log)
    out["levels_quality"] = _from_run("fewer levels (ddpm-K, ddim-K vs ddpm-100)",
                                      lambda run, log: bench_levels_quality(run, levels=levels, log=log), reproduce, log)
    quality = out["levels_quality"] if "gammas" in out["levels_quality"] else None
    out["levels_target"] = levels_target(out["composed_levels"], quality, composed_target_s(out["peak"]))
    return out


def composed_target_s(peak: dict) -> float:
    """The target for 250 composed trajectories of 2 policies: 1 s on an AVX-512 CPU, 3 s on any other."""
    return 1.0 if "AVX512" in str(peak.get("cpu_capability", "")) else COMPOSED_LEVELS_TARGET_S


def _from_run(what: str, fn, reproduce: StudyRun | None, log) -> dict:
    """``fn(reproduce, log=log)`` (a measurement on the last reproduce run's policies), or why it was skipped."""
    from motioncomp.runtime.errors import MotioncompError

    if reproduce is None:
        return {"skipped": "no reproduce run given"}
    t0 = time.perf_counter()
    log(f"[bench] {what} ...")
    try:
        result = fn(reproduce, log=log)
    except MotioncompError as e:
        log(f"[bench] {what} skipped: {e}")
        return {"skipped": str(e)}
    log(f"[bench] {what} done in {time.perf_counter() - t0:.1f} s")
    return result
