"""The bench block of BENCHMARKS.md: the headline rows of a :func:`~motioncomp.bench.run.run_benchmarks` result
and its sections (quality, products, Table I samplers, fit, levels), written between the block's markers."""

from __future__ import annotations

from pathlib import Path

from motioncomp.bench.markdown import render_rows, replace_block
from motioncomp.bench.run import COMPOSED_250_TARGET_S, EVAL_RATIO_TARGET, REPRODUCE_TARGET_S, TRAIN_PEAK_TARGET
from motioncomp.diffusion.representation import KIND
from motioncomp.runtime.files import atomic_write_json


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
    for row in r.get("backends", {}).get("rows", []):
        m = row["median_s"]
        rows.append((f"--backend auto, {row['experts']} polic{'y' if row['experts'] == 1 else 'ies'}, "
                     f"n = {row['n']}, ddpm-{row['steps']}", f"{row['auto_picks']}: {m['auto']:.3f} s against torch "
                     f"{m['torch auto']:.3f} s ({row['auto_speedup']:.2f}x)", "–", "–"))
    rep = r.get("reproduce")
    if rep and rep.get("wall_s"):
        rows.append((f"reproduce --preset {rep['preset']}, wall from an empty run directory",
                     f"{rep['wall_s'] / 60:.1f} min ({rep['total_s'] / 60:.1f} min of stage time)", "<= 15 min (quick)",
                     ok(rep["wall_s"] <= REPRODUCE_TARGET_S) if rep["preset"] == "quick" else "–"))
    elif rep and rep.get("total_s"):
        rows.append((f"reproduce --preset {rep['preset']}, stage time (no whole run from empty logged)",
                     f"{rep['total_s'] / 60:.1f} min", "–", "–"))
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
