"""Fewer levels: ddpm-K and ddim-K against ddpm-100, in speed (250 composed trajectories) and in MMD-FK.

Two measurements, joined by :func:`levels_target`:

- :func:`bench_composed_levels`: seconds for 250 trajectories of a 2-policy blend with each sampler on the
  trailing grid of K levels, timed interleaved (every configuration once per round), beside the fp32 FLOP
  floor at the matmul peak measured in the same run (before and after; the higher one counts). Both wall
  and CPU seconds (the process's, all threads): on shared cores the CPU seconds and their floor ratio
  are what a quiet machine would show at one thread, where the wall time counts the other jobs too;
- :func:`bench_levels_quality`: on a finished study run's policies, the blend's MMD-FK at each kernel width
  gamma to the spiral and to the scaled superposition, with ddpm-100's bootstrap interval as the yardstick
  (:mod:`motioncomp.bench.quality` draws and scores the samples).

The number of levels is a sampler argument everywhere (``--steps`` of ``sample`` and ``compose``,
``--levels`` of ``bench``); the study's samplers keep their defaults (docs/samplers.md, "Fewer levels").
"""

from __future__ import annotations

import statistics
import time
from typing import Sequence

import torch

from motioncomp.bench.common import matmul_peak_gflops
from motioncomp.bench.quality import StudyRun, draw_samples, score_samples
from motioncomp.diffusion.representation import DEFAULT_KIND

LEVELS = (10, 20, 50, 100)
SAMPLERS = ("ddpm", "ddim")
GAMMAS = (1.0, 100.0)
REFERENCE = "ddpm-100"


def level_configs(levels: Sequence[int] = LEVELS, samplers: Sequence[str] = SAMPLERS) -> dict[str, tuple]:
    """name -> (sampler, K, options, precision) for every sampler at every K, ddpm-100 (the yardstick) first."""
    out = {REFERENCE: ("ddpm", 100, {}, "fp32")}
    for sampler in samplers:
        for k in sorted(levels):
            out.setdefault(f"{sampler}-{k}", (sampler, int(k), {}, "fp32"))
    return out


def bench_composed_levels(n: int = 250, levels: Sequence[int] = LEVELS, samplers: Sequence[str] = SAMPLERS,
                          preset: str = "cpu", repeats: int = 3, device: str = "cpu", kind: str = DEFAULT_KIND,
                          peak_n: int = 1024) -> dict:
    """Median seconds of ``n`` trajectories of a 0.5/0.5 blend of 2 random-weight policies for every
    configuration of :func:`level_configs`, each with its fp32 FLOP floor (the peak of a ``peak_n`` square
    matmul) and time / floor."""
    from motioncomp.bench.sampling import random_policies
    from motioncomp.sampling.composition import Composition
    from motioncomp.sampling.samplers import sample

    policies = random_policies(2, preset, device=device, kind=kind)
    comp = Composition(policies, [0.5, 0.5], "blend")
    obs = torch.zeros(n, 7, device=device)
    configs = level_configs(levels, samplers)
    fns = {name: lambda s=s, k=k: sample(comp, n, obs=obs, sampler=s, steps=k,
                                         generator=torch.Generator().manual_seed(0))
           for name, (s, k, _, _) in configs.items()}
    clocks = {"wall": time.perf_counter, "cpu": time.process_time}
    peak = {c: matmul_peak_gflops(peak_n, device=device, clock=clock)["gflops"] for c, clock in clocks.items()}
    sample(comp, n, obs=obs, sampler="ddim", steps=4, generator=torch.Generator().manual_seed(0))  # warm-up
    wall: dict[str, list[float]] = {name: [] for name in fns}
    cpu: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):  # both clocks on every call, the configurations in turn within each round
        for name, fn in fns.items():
            w0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall[name].append(time.perf_counter() - w0)
            cpu[name].append(time.process_time() - c0)
    peak = {c: max(peak[c], matmul_peak_gflops(peak_n, device=device, clock=clock)["gflops"])
            for c, clock in clocks.items()}
    per_level = n * 2 * policies[0].model.flops_per_sample()
    rows = {}
    for name, (s, k, _, _) in configs.items():
        median, cpu_median = statistics.median(wall[name]), statistics.median(cpu[name])
        floor, cpu_floor = k * per_level / (peak["wall"] * 1e9), k * per_level / (peak["cpu"] * 1e9)
        rows[name] = {"sampler": s, "steps": k, "median_s": median, "times": wall[name], "flop_floor_s": floor,
                      "floor_ratio": median / floor, "cpu_median_s": cpu_median, "cpu_times": cpu[name],
                      "cpu_flop_floor_s": cpu_floor, "cpu_floor_ratio": cpu_median / cpu_floor}
    return {"n": n, "representation": kind, "rows_per_sample": policies[0].event_shape[0], "peak_gflops": peak["wall"],
            "cpu_peak_gflops": peak["cpu"], "threads": torch.get_num_threads(), "repeats": repeats, "configs": rows}


def bench_levels_quality(run: StudyRun, levels: Sequence[int] = LEVELS, samplers: Sequence[str] = SAMPLERS,
                         gammas: Sequence[float] = GAMMAS, seed: int = 0, n_boot: int = 200, log=print) -> dict:
    """MMD-FK of every configuration of :func:`level_configs` on ``run``'s policies at each of ``gammas``
    (one set of samples, scored once per gamma), with the noise floors and the ddpm-100 interval checks."""
    sets, rows = draw_samples(run, level_configs(levels, samplers), seed, log)
    by_gamma = {}
    for gamma in gammas:
        floors, scored = score_samples(sets, rows, gamma=gamma, n_boot=n_boot, seed=seed)
        by_gamma[f"{gamma:g}"] = {"floors": floors, "rows": scored}
    return {"run_dir": str(run.root), "n": len(sets[REFERENCE].q), "seed": seed, "n_boot": n_boot,
            "gammas": by_gamma}


def inside_reference(quality: dict, name: str) -> bool:
    """Whether configuration ``name``'s MMD-FK to the spiral and to the scaled superposition lies inside ddpm-100's
    interval at every gamma of ``quality`` (a :func:`bench_levels_quality` result)."""
    rows = [g["rows"][name] for g in quality["gammas"].values()]
    return all(r["mmd_spiral_within_ddpm100_ci"] and r["mmd_scaled_within_ddpm100_ci"] for r in rows)


def levels_target(speed: dict, quality: dict | None, target_s: float) -> dict:
    """The fastest configuration of ``speed`` (:func:`bench_composed_levels`) under ``target_s`` whose MMD-FK lies
    inside ddpm-100's interval (:func:`inside_reference`; without ``quality``, speed alone), else the fastest one
    inside the interval with the seconds by which it misses; judged on wall seconds, CPU seconds beside them."""
    names = sorted(speed["configs"], key=lambda k: speed["configs"][k]["median_s"])
    inside = [k for k in names if quality is None or k == REFERENCE
              or (k in quality["gammas"][next(iter(quality["gammas"]))]["rows"] and inside_reference(quality, k))]
    best = inside[0]
    seconds = speed["configs"][best]["median_s"]
    return {"config": best, "median_s": seconds, "cpu_median_s": speed["configs"][best]["cpu_median_s"],
            "target_s": target_s, "met": seconds < target_s,
            "miss_s": max(seconds - target_s, 0.0), "quality_checked": quality is not None}


def levels_rows(speed: dict, target: dict | None) -> list[tuple[str, str, str, str]]:
    """Summary rows of BENCHMARKS.md: each configuration's seconds against its FLOP floor, then the target row."""
    rep = f"{speed['representation']}, {speed['rows_per_sample']} rows, {speed['threads']} thread(s)"
    out = []
    for name, c in speed["configs"].items():
        value = (f"{c['median_s']:.2f} s wall = {c['floor_ratio']:.2f} x FLOP floor ({c['flop_floor_s']:.2f} s); "
                 f"{c['cpu_median_s']:.2f} s CPU = {c['cpu_floor_ratio']:.2f} x ({c['cpu_flop_floor_s']:.2f} s)")
        out.append((f"{speed['n']} composed trajectories, 2 policies ({rep}), {name}, fp32", value,
                    "<= 1.3 x floor (CPU s)", "yes" if c["cpu_floor_ratio"] <= 1.3 else "**no**"))
    if target is not None:
        how = "MMD-FK inside ddpm-100's interval" if target["quality_checked"] else "MMD-FK not checked (no run)"
        miss = "" if target["met"] else f", misses by {target['miss_s']:.2f} s"
        out.append((f"{speed['n']} composed trajectories, 2 policies: fastest configuration with {how}",
                    f"{target['config']}: {target['median_s']:.2f} s wall ({target['cpu_median_s']:.2f} s CPU){miss}",
                    f"< {target['target_s']:g} s (wall)",
                    "yes" if target["met"] else "**no**"))
    return out


def levels_section(quality: dict) -> str:
    """The BENCHMARKS.md table of :func:`bench_levels_quality`: MMD-FK per configuration and gamma."""
    from motioncomp.bench.markdown import render_rows

    if "gammas" not in quality:
        return f"Fewer levels: skipped ({quality.get('skipped', 'not run')})."
    cell = lambda m, ok: f"{m['value']:.4f} [{m['low']:.4f}, {m['high']:.4f}]{'' if ok else ' (out)'}"  # noqa: E731
    gammas = list(quality["gammas"])
    header = ("sampler", "evaluations per policy", "s") + tuple(
        f"γ={g}: to {what}" for g in gammas for what in ("spiral", "scaled superposition"))
    first = quality["gammas"][gammas[0]]["rows"]
    rows = []
    for name, r in first.items():
        cells = []
        for g in gammas:
            s = quality["gammas"][g]["rows"][name]
            cells += [cell(s["mmd_spiral"], s["mmd_spiral_within_ddpm100_ci"]),
                      cell(s["mmd_scaled"], s["mmd_scaled_within_ddpm100_ci"])]
        rows.append((name, str(r["evaluations"]), f"{r['seconds']:.1f}", *cells))
    floors = []
    for g in gammas:
        fl = quality["gammas"][g]["floors"]
        floors += [cell(m, True) for m in fl.values()]
    rows.append(("noise floor (draw 0 vs 1)", "–", "–", *floors))
    return (f"Fewer levels (blend 0.5 reach+x / 0.5 circle-yz on the reproduce run's policies, {quality['n']} held-out "
            f"initial states, seed {quality['seed']}; MMD-FK paired, 95% bootstrap CI of {quality['n_boot']} "
            f"replicates; '(out)': outside ddpm-100's interval):\n\n" + render_rows(rows, header=header))
