"""``reproduce``: the paper's whole study as one cached pipeline, ending in a report.

Stages, in order: held-out initial states, each dataset, each policy, samples and compositions,
ground truths at the held-out initial states, videos, one evaluation per experiment (its numbers,
figures and claims in ``results/<exp>/result.json``), and the report: ``results.json``,
``report.md`` and ``report.html`` in the output directory. Every stage is reused when its
recorded config still matches (see :mod:`motioncomp.study.cache`), so a second run, or
a run after an interruption, only does what is missing; training resumes where it stopped.

Experiments: ``toy2d`` (Fig. 2), ``table1``, ``table2``, ``fig4`` and ``fig5`` (with Table III;
``table3`` selects both), ``fewshot`` (weights fitted to a few demonstrations, DSE) and
``executability`` (smoothness and physics execution of every sampled set) and ``obstacles`` (composed skills in
generated scenes against baselines). ``only`` runs a
subset; the report then holds every experiment whose results are up to date in the output
directory.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from motioncomp.metrics import DEFAULT_GAMMA
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_json, read_json
from motioncomp.runtime.threads import use_threads
from motioncomp.study import formatting, report, report_html, scoreboard, training
from motioncomp.study.cache import STAGE_FILE, Pipeline, Stage, StageContext, source_hash
from motioncomp.study.executors import LocalExecutor, RayExecutor, make_executor
from motioncomp.study.experiments import executability, fewshot, modes, obstacles, table1, table2, toy2d
from motioncomp.study.layout import RESULT_FILE, RESULTS_FILE, RUNS_FILE
from motioncomp.study.plan import Study
from motioncomp.study.presets import get_preset
from motioncomp.viz import curves

EXPERIMENTS = ("toy2d", "table1", "table2", "fig4", "fig5", "fewshot", "executability", "obstacles")
ALIASES = {"table3": ("fig4", "fig5"), "fig2": ("toy2d",), "all": EXPERIMENTS}
REPORT_FILES = (RESULTS_FILE, "report.md", "report.html")
# Each experiment's module (measure, claims, report, figures) and its planner.
PLANS = {"toy2d": (toy2d, toy2d.plan), "table1": (table1, table1.plan), "table2": (table2, table2.plan),
         "fig4": (modes, lambda s: modes.plan(s, "fig4")), "fig5": (modes, lambda s: modes.plan(s, "fig5")),
         "fewshot": (fewshot, fewshot.plan), "executability": (executability, executability.plan),
         "obstacles": (obstacles, obstacles.plan)}
# Stage-key prefixes and how the report's timing table groups them.
TIMING_GROUPS = (("eval/", "initial states"), ("data/", "generate datasets"), ("policies/", "train policies"),
                 ("gt/", "ground truths"), ("samples/", "sample and compose"), ("toy2d/", "toy2d"),
                 ("videos/", "videos"), ("results/", "evaluate"), ("fewshot/", "few-shot fits"),
                 ("obstacles/", "obstacle study"))


def select_experiments(only: str | None) -> list[str]:
    """The experiments named by ``only`` (comma-separated names or aliases; None: all), in study order."""
    if only is None:
        return list(EXPERIMENTS)
    chosen: set[str] = set()
    for name in (n.strip() for n in only.split(",")):
        if name in EXPERIMENTS:
            chosen.add(name)
        elif name in ALIASES:
            chosen.update(ALIASES[name])
        else:
            valid = ", ".join([*EXPERIMENTS, *ALIASES])
            raise MotioncompError(f"unknown experiment '{name}' for --only (valid: {valid})")
    return [e for e in EXPERIMENTS if e in chosen]


def plan_study(pipeline: Pipeline, preset: str, device: str, samplers: str | None = None,
               levels: int | None = None) -> tuple[Study, dict[str, str]]:
    """Plan every experiment of the study into ``pipeline`` (``samplers``: comma-separated, and ``levels``, instead
    of the preset's); returns the study and each experiment's result key."""
    study = Study(pipeline, get_preset(preset, samplers, levels), device)
    study.initial_states()
    return study, {name: study.result(name, PLANS[name][0], PLANS[name][1](study)) for name in EXPERIMENTS}


def _timings(pipeline: Pipeline, keys: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for key in keys:
        rec = pipeline.record(key)
        group = next((g for prefix, g in TIMING_GROUPS if key.startswith(prefix)), "other")
        out[group] = out.get(group, 0.0) + (rec["seconds"] if rec else 0.0)
    out["total (compute, all stages)"] = sum(out.values())
    return {k: round(v, 1) for k, v in out.items()}


def _seeds(pipeline: Pipeline, keys: list[str]) -> dict[str, int]:
    return {k: pipeline.stages[k].config["seed"] for k in keys if "seed" in pipeline.stages[k].config}


def _report_stage(pipeline: Pipeline, study: Study, results: dict[str, str], machine: dict) -> Stage:
    from motioncomp.diffusion.train import TrainConfig

    p = study.preset
    parameterisation = getattr(TrainConfig(), "parameterisation", "eps")
    hashes = {name: pipeline.hash(key) for name, key in results.items()}
    used = pipeline.closure(results.values())
    timings = _timings(pipeline, used)
    meta = {
        "preset": p.name, "model preset": p.model_preset, "demonstrations per policy": p.n_demos,
        "training steps per policy": p.train_steps, "network output": f"{parameterisation}-prediction",
        "held-out initial states (samples per composition)": p.n_eval,
        "samplers": ", ".join(p.samplers), "levels (Tables I-III, executability)": p.levels("tables") or "T (all)",
        "levels (few-shot)": p.levels("fewshot") or "T (all)", "levels (obstacle study)": p.levels("obstacles") or "T (all)",
        "ULA options": ", ".join(f"{k}={v}" for k, v in p.ula.items()) or "sampler defaults",
        "gamma (1/m^2)": DEFAULT_GAMMA,
        "MMD protocol": "paired: every ground truth and noise floor drawn at the samples' own initial states",
        "bootstrap": f"{p.n_boot} replicates, 95% percentile intervals",
        "seeds": f"base seed {p.seed}; every stage's seed is derived from it and its name (meta.stage_seeds)",
        "note": "absolute MMD-FK values depend on gamma, the horizon L and the control points; "
                "compare directions with the paper",
        "experiments": ", ".join(results),
        "machine": f"{machine.get('processor')}, {machine.get('cores')} cores, torch {machine.get('torch')}, "
                   f"device {machine.get('device')}",
        "preset_config": p.to_dict(), "stage_seeds": _seeds(pipeline, used), "machine_info": machine,
        "timings": timings, "total_s": timings["total (compute, all stages)"],
    }
    # the policies' hashes are in the experiments' (they sample from them), so the training section needs no more
    cfg = {"experiments": hashes, "meta": meta,
           "code": source_hash(report, report_html, formatting, scoreboard, training, curves)}

    def run(ctx: StageContext) -> dict:
        exps = {name: read_json(ctx.path(key) / RESULT_FILE) for name, key in results.items()}
        doc = {"meta": meta, "experiments": exps}
        runs = training.policy_runs(pipeline.stages, used, ctx.root)
        section = training.training_section(runs, ctx.root, ctx.dir / training.FIGURE_NAME)
        if section is not None:  # each trained policy's loss curves, after the experiments
            doc[training.TRAINING_KEY] = section
        atomic_write_json(ctx.root / RESULTS_FILE, doc)
        md, html = report.write_report(doc, ctx.root)
        return {"results": RESULTS_FILE, "report_md": md.name, "report_html": html.name}

    return Stage("report", "write report", cfg, run)  # no deps: the results' hashes are in its config


def reproduce(preset: str = "quick", out: str | Path = "runs/paper", only: str | None = None,
              device: str = "auto", progress: bool = True, threads: int | None = None, log=None,
              samplers: str | None = None, executor: str = "local", address: str | None = None,
              ray_cpus: int | None = None, train_cpus: int = 1, jobs: int | None = None,
              levels: int | None = None) -> dict:
    """Run (or resume) the study with ``preset`` into ``out``; returns paths, per-stage status and seconds.

    ``only`` restricts the run to some experiments (comma-separated: toy2d, table1, table2, fig4,
    fig5, or table3 for fig4+fig5). ``samplers`` (comma-separated registry names, e.g. ``ddpm,ula,smc``)
    replaces the preset's samplers of the compositions; stages of samplers already run are reused. ``levels``
    replaces the preset's levels of every composition's reverse chain (the report names them). ``threads`` sets torch's CPU threads for the run (restored
    afterwards; None: the cores other processes leave free, :func:`motioncomp.runtime.threads.use_threads`).
    ``log`` receives the per-stage progress lines (default stderr). ``executor`` runs the stages:
    ``local`` on this machine, ``jobs`` stages at once (None: one a usable core on a CPU, one on a GPU;
    1: in this process, in order); ``ray`` as Ray tasks in parallel, on the cluster at ``address`` or on a
    local Ray with ``ray_cpus`` CPUs, training with ``train_cpus`` CPUs and threads per policy
    (:mod:`motioncomp.study.executors`).
    """
    from motioncomp.runtime.device import resolve_device

    import torch

    if threads is not None and threads <= 0:
        raise MotioncompError(f"threads must be > 0, got {threads}")
    chosen = select_experiments(only)
    p = get_preset(preset, samplers, levels)  # bad names fail before anything runs
    dev = str(resolve_device(device))
    runner = make_executor(executor, address, ray_cpus, dev, train_cpus, p.gen_workers, Path(out), jobs, threads)
    before = torch.get_num_threads()
    use_threads(threads, progress)
    try:
        with runner:  # Ray connects (or fails) before the planning
            return _reproduce(preset, Path(out), chosen, device, progress, log, samplers, runner, levels)
    finally:
        torch.set_num_threads(before)


def _reproduce(preset: str, out: Path, chosen: list[str], device: str, progress: bool, log,
               samplers: str | None, runner: LocalExecutor | RayExecutor, levels: int | None = None) -> dict:
    from motioncomp.runtime.device import machine_info, resolve_device

    t0 = time.perf_counter()
    dev = str(resolve_device(device))
    pipeline = Pipeline(out, progress=progress, log=log)
    study, result_keys = plan_study(pipeline, preset, dev, samplers, levels)
    keys = [result_keys[e] for e in chosen]
    total = len(pipeline.closure(keys)) + 1
    runner.device = dev
    pipeline.run(keys, total=total, executor=runner)
    fresh = {e: k for e, k in result_keys.items() if pipeline.record(k) is not None}
    machine = {k: v for k, v in machine_info().items() if k != "torch_threads"} | {"device": dev}
    report_key = pipeline.add(_report_stage(pipeline, study, fresh, machine))
    # The report is reused only if its inputs match and its files are still there.
    if any(not (out / f).is_file() for f in REPORT_FILES):
        (out / report_key / STAGE_FILE).unlink(missing_ok=True)
    pipeline.run([report_key], start=total - 1, total=total)
    res = {"out": str(out), "results": str(out / RESULTS_FILE), "report_md": str(out / "report.md"),
           "report_html": str(out / "report.html"), "experiments": list(fresh), "stages": dict(pipeline.status),
           "seconds": time.perf_counter() - t0}
    _log_run(out, preset, chosen, res)
    return res


def _log_run(out: Path, preset: str, chosen: list[str], res: dict) -> None:
    """Append this invocation's wall time and stage counts to ``out/runs.jsonl`` (read by ``motioncomp bench``)."""
    ran = sum(s == "ran" for s in res["stages"].values())
    entry = {"time": round(time.time(), 3), "preset": preset, "experiments": chosen,
             "whole": set(chosen) == set(EXPERIMENTS), "wall_s": round(res["seconds"], 1), "ran": ran,
             "reused": len(res["stages"]) - ran}
    with open(out / RUNS_FILE, "a") as f:
        f.write(json.dumps(entry) + "\n")
