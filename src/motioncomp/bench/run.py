"""``motioncomp bench``: every speed measurement of the project in one run, written to its block of BENCHMARKS.md.

Sections: the fp32 matmul peak (the ceiling for the training ratio), FK and IK, training,
sampling and composition, MMD-FK, the samplers' errors on analytic products
(:mod:`~motioncomp.bench.products`), and the end-to-end ``reproduce`` timings read from the last
run's ``results.json`` (not rerun); on that run's policies, cheaper samplers on a blend
(:mod:`~motioncomp.bench.quality`), every sampler on the Table I product
(:mod:`~motioncomp.bench.table1_samplers`) and fitting weights to few demonstrations (:mod:`~motioncomp.bench.fit`). ``quick`` shrinks sizes and repeats for a look in minutes.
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
from motioncomp.bench.markdown import render_rows, replace_block
from motioncomp.bench.quality import StudyRun
from motioncomp.diffusion.representation import DEFAULT_KIND, KIND
from motioncomp.runtime.files import atomic_write_json
from motioncomp.runtime.precision import resolve_precision

COMPOSED_250_TARGET_S = 8.0
COMPOSED_LEVELS_TARGET_S = 3.0
EVAL_RATIO_TARGET = 1.15
TRAIN_PEAK_TARGET = 0.45
REPRODUCE_TARGET_S = 20 * 60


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
    """Per-stage wall times recorded by the last ``motioncomp reproduce`` in its ``results_file``, if any."""
    path = Path(results_file)
    if not path.is_file():
        return None
    meta = json.loads(path.read_text()).get("meta", {})
    return {"preset": meta.get("preset"), "timings": meta.get("timings", {}), "total_s": meta.get("total_s")}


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


def summary_rows(r: dict) -> list[tuple[str, str, str, str]]:
    """The headline rows of BENCHMARKS.md: quantity, value, target, met."""
    ok = lambda b: "yes" if b else "**no**"  # noqa: E731
    peak = r["peak"]
    cpu = f", CPU {peak['cpu_capability']}{', native bf16' if peak.get('native_bf16') else ''}" \
        if "cpu_capability" in peak else ""
    rows = [("fp32 matmul peak", f"{peak['gflops']:.1f} GFLOP/s ({peak['threads']} threads{cpu})", "–", "–")]
    fk = r["fk"]["points_configs_per_s"]
    rows.append(("FK control points", f"{fk / 1e3:.0f}k configs/s", ">= 200k/s on one core", ok(fk >= 2e5)))
    g = r["generate"]["median_s"]
    rows.append(("generate 250 demos (L=64), IK included", f"{g:.2f} s ({250 / g:.0f} demos/s)", "< 10 s", ok(g < 10)))
    mmd_s = r["mmd"]["mmd_fk_median_s"]
    rows.append(("MMD-FK 1000 x 1000", f"{mmd_s:.2f} s", "< 2 s", ok(mmd_s < 2)))
    tr = r["training_cpu"]
    rows.append((f"training, cpu preset ({tr.get('rows', 64)} rows)",
                 f"{tr['samples_per_s']:.0f} samples/s, {tr['train_gflops']:.1f} GFLOP/s "
                 f"= {100 * tr['fraction_of_peak']:.0f}% of peak", ">= 45% of peak",
                 ok(tr["fraction_of_peak"] >= TRAIN_PEAK_TARGET)))
    rows.append(("training, cpu preset, full run (projected)", f"{tr['projected_train_s']:.0f} s", "<= 300 s",
                 ok(tr["projected_train_s"] <= 300)))
    ec = r["eval_cost"]
    for k in (2, 3):
        ratio = ec[f"N{k}_models_ratio"]
        rows.append((f"composed eval cost, N={k}", f"{ratio:.2f} x N x single", f"<= {EVAL_RATIO_TARGET}",
                     ok(ratio <= EVAL_RATIO_TARGET)))
    for key in ("composed_250", "composed_250_default"):
        if key in r:
            rows += _composed_rows(r[key], ok)
    if "composed_levels" in r:
        from motioncomp.bench.levels import levels_rows

        rows += levels_rows(r["composed_levels"], r.get("levels_target"))
    tps = r["sampling"]["trajectories_per_s"]
    for key, v in tps.items():
        rows.append((f"sampling {key}", f"{v:.1f} traj/s", "–", "–"))
    for k in (2, 3):
        if f"naive_ddpm_N{k}" in tps and f"ddpm_N{k}" in tps:
            rows.append((f"ours / naive loop (diffusers step, eps per expert), ddpm N={k}",
                         f"{tps[f'ddpm_N{k}'] / tps[f'naive_ddpm_N{k}']:.2f}x faster", "–", "–"))
    for k, v in r.get("obstacle_methods", {}).get("methods", {}).items():
        rows.append((f"constrained sampling, 4 obstacles: {k}", f"{1e3 * v['s_per_sample']:.0f} ms/sample "
                     f"({v['vs_raw']:.1f}x raw)", "<= 3x raw (ours)" if k.startswith("ours") else "–",
                     ok(v["vs_raw"] <= 3.0) if k.startswith("ours") else "–"))
    rep = r.get("reproduce")
    if rep and rep.get("total_s"):
        rows.append((f"reproduce --preset {rep['preset']}", f"{rep['total_s'] / 60:.1f} min", "< 20 min (quick)",
                     ok(rep["total_s"] < REPRODUCE_TARGET_S) if rep["preset"] == "quick" else "–"))
    return rows


def _composed_rows(c250: dict, ok) -> list[tuple]:
    """Summary rows of one :func:`bench_composed_250` result (fp32, and bf16 when measured)."""
    rep = f"{c250.get('representation', KIND)}, {c250.get('rows', 64)} rows"
    floor = f" (fp32 FLOP floor at the peak: {c250['fp32_flop_floor_s']:.1f} s)" if "fp32_flop_floor_s" in c250 else ""
    rows = [(f"250 composed trajectories, 2 policies ({rep}), ddpm-100, fp32", f"{c250['median_s']:.1f} s{floor}",
             "< 8 s", ok(c250["median_s"] < COMPOSED_250_TARGET_S))]
    if "bf16_median_s" in c250:
        b = c250["bf16_median_s"]
        rows.append((f"250 composed trajectories, 2 policies ({rep}), ddpm-100, bf16 networks", f"{b:.1f} s", "< 8 s",
                     ok(b < COMPOSED_250_TARGET_S)))
    return rows


def write_benchmarks(result: dict, out: Path = Path("BENCHMARKS.md"), json_path: Path | None = None) -> None:
    """Replace bench's marked block in ``out`` by this run's dated section (the rest of ``out`` is kept as it is;
    see :func:`~motioncomp.bench.markdown.replace_block`); optionally dump the raw dict as JSON."""
    mi = result["machine"]
    title = (f"## Latest `motioncomp bench`: {result['date']} — {mi['processor']}, {mi['cores']} cores, "
             f"torch {mi['torch']}")
    if "gpu" in mi:
        title += f", {mi['gpu']}"
    lines = [title, "", f"Device: {result['device']}; quick: {result['quick']}; python {mi['python']}.", "",
             render_rows(summary_rows(result))]
    rep = result.get("reproduce")
    if rep and rep.get("timings"):
        lines += ["", "`reproduce` stages (from the last run's results.json):", "", "| stage | s |", "|---|---|"]
        lines += [f"| {k} | {v:.1f} |" for k, v in rep["timings"].items()]
    if result.get("quality"):
        from motioncomp.bench.quality import quality_section

        lines += ["", quality_section(result["quality"])]
    if result.get("products"):
        from motioncomp.bench.products import products_section

        lines += ["", products_section(result["products"])]
    if result.get("table1_samplers"):
        from motioncomp.bench.table1_samplers import table1_section

        lines += ["", table1_section(result["table1_samplers"])]
    if result.get("fit"):
        from motioncomp.bench.fit import fit_section

        lines += ["", fit_section(result["fit"])]
    if result.get("levels_quality"):
        from motioncomp.bench.levels import levels_section

        lines += ["", levels_section(result["levels_quality"])]
    replace_block(out, "\n".join(lines))
    if json_path is not None:
        atomic_write_json(json_path, result)
