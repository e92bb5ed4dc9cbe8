"""``toy2d``, ``reproduce`` and ``train-many``: the 2-D toy of the paper's Fig. 2, the whole study, cached stage by
stage, and a skill library."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import tyro

from motioncomp.sampling.registry import SAMPLERS


def toy2d(
    out: Path,
    weights: str = "1:1,2:1,1:2",
    sampler: Literal[tuple(SAMPLERS)] = "ddpm",
    analytic: bool = False,
    n: int = 1000,
    mode: Literal["blend", "product"] = "blend",
    stds: str = "1,1",
    seed: int = 0,
    progress: bool = True,
    overwrite: bool = False,
) -> None:
    """The 2-D toy (paper Fig. 2): compose the diffusion models of N((5,5), s1^2 I) and N((-5,-5), s2^2 I).

    Writes OUT/toy2d.png (the two experts, then each weighting), OUT/samples.npz and OUT/stats.json
    (mean and covariance of each weighting next to the exact product's).

    Args:
        out: Output directory.
        weights: Weightings w1:w2, comma-separated.
        sampler: A registered sampler with its defaults (ddpm, ddim, ula, uhmc, smc; mala and hmc need energies,
            which the toy's experts lack).
        analytic: Use the exact denoisers instead of small MLPs trained on samples (a few seconds).
        n: Samples per panel.
        mode: blend (weights normalised) or product (as given).
        stds: The experts' standard deviations s1,s2.
        seed: Seed of training and sampling.
        progress: Show progress bars.
        overwrite: Replace an earlier toy2d output in OUT.
    """
    from motioncomp.commands.checks import check_toy2d
    from motioncomp.commands.outputs import hold_outputs
    from motioncomp.runtime.errors import MotioncompError

    hold_outputs([("--out", out)], lambda: check_toy2d(out, n, seed, overwrite))
    from motioncomp.runtime.values import parse_numbers

    pairs = [parse_numbers(w, ":", "--weights") for w in weights.split(",")]
    if any(len(p) != 2 for p in pairs):
        raise MotioncompError(f"--weights must be pairs w1:w2 separated by commas, got '{weights}'")
    std_values = parse_numbers(stds, ",", "--stds")
    from motioncomp.toy.toy2d import toy2d as run_toy2d

    result = run_toy2d(pairs, sampler, analytic, n, out, seed, mode, std_values, progress)
    for row in result["weightings"]:
        mean = ", ".join(f"{v:.2f}" for v in row["mean"])
        exact = ", ".join(f"{v:.2f}" for v in row["exact_mean"])
        var = ", ".join(f"{row['cov'][i][i]:.2f}" for i in range(2))
        evar = ", ".join(f"{row['exact_cov'][i][i]:.2f}" for i in range(2))
        print(f"w={row['weights']}: mean ({mean}) exact ({exact}); var ({var}) exact ({evar})")
    print(f"wrote {out}/toy2d.png, samples.npz, stats.json")


def reproduce(
    preset: Literal["quick", "paper", "smoke"] = "quick",
    out: Path = Path("runs/paper"),
    only: str | None = None,
    device: str = "auto",
    progress: bool = True,
    threads: int | None = None,
    samplers: str | None = None,
    levels: int | None = None,
    report_only: bool = False,
    executor: Literal["local", "ray"] = "local",
    address: str | None = None,
    ray_cpus: int | None = None,
    train_cpus: int = 1,
    jobs: int | None = None,
    plan_only: bool = False,
) -> None:
    """Reproduce the paper: generate the datasets, train the policies, compose, evaluate, plot, render, report.

    Writes report.md, a self-contained report.html, results.json (every number in the report),
    PNG figures and MP4 videos into OUT. Each stage is reused when its output exists and its
    recorded config matches, so a second run, or one after an interruption, skips finished work
    (training resumes). Presets: quick (default, a 2-core CPU, 11 to 14 minutes), paper (DiT-S,
    long training, for a GPU), smoke (tiny, about a minute, meaningless numbers).

    Args:
        preset: Sizes of the run.
        out: Output directory.
        only: Run only these experiments (comma-separated: toy2d, table1, table2, fig4, fig5; table3 = fig4,fig5).
        device: auto (cuda, then mps, then cpu), cpu, cuda, ...
        progress: Show progress bars inside the stages (with --jobs 1; side by side, a stage logs its start and end).
        threads: torch CPU threads of stages run one after another (--jobs 1; default: OMP_NUM_THREADS if set, else
            the cores other processes leave free).
        samplers: Samplers of the compositions, comma-separated (default: the preset's, ddpm,ula), from ddpm, ddim,
            ula, uhmc, smc; each with its defaults (docs/samplers.md). Stages already run are reused.
        levels: Levels of every composition's reverse chain (default: the preset's, which the report names; fewer
            are cheaper, docs/presets.md "Levels").
        report_only: Only re-render report.md and report.html from OUT/results.json; runs no stage.
        executor: local (this machine: stages side by side, --jobs at once) or ray (stages as Ray tasks).
        address: The Ray cluster to use (host:port from `ray start --head`, or auto); default: a local Ray.
        ray_cpus: CPUs of the local Ray (default: all cores).
        train_cpus: CPUs and torch threads per training task on Ray without a GPU.
        jobs: Stages at once on the local executor, each in its own process with one torch thread (default: one a
            core on a CPU, so two policies train side by side on 2 cores; 1 on a GPU or with --threads). 1: one
            after another in this process, with --threads.
        plan_only: Print the plan's critical path and speed-up bounds for 1-16 workers from the stage times
            recorded in OUT (a finished run); runs no stage.
    """
    if report_only:  # re-renders the report of an existing OUT; writes nothing else
        from motioncomp.study.report import render_report

        md, page = render_report(out)
        print(f"report: {md} and {page}")
        return
    if plan_only:
        from motioncomp.study.sizing import print_plan

        print_plan(preset, out, only, samplers, device)
        return
    from motioncomp.commands.outputs import hold_outputs
    from motioncomp.study.presets import check_reproduce

    hold_outputs([("--out", out)], lambda: check_reproduce(out, threads, device, samplers, levels))
    from motioncomp.study.reproduce import reproduce as run

    result = run(preset=preset, out=out, only=only, device=device, progress=progress,
                 threads=threads, samplers=samplers, executor=executor, address=address, ray_cpus=ray_cpus,
                 train_cpus=train_cpus, jobs=jobs, levels=levels)
    ran = sum(s == "ran" for s in result["stages"].values())
    print(f"report: {result['report_md']} and {result['report_html']} (results: {result['results']}); "
          f"{ran} stages ran, {len(result['stages']) - ran} reused, {result['seconds']:.1f} s")


def train_many(
    specs: Annotated[list[str], tyro.conf.arg(metavar="SPEC"), tyro.conf.Positional],
    out: Path,
    preset: Literal["quick", "paper", "smoke"] = "quick",
    steps: int | None = None,
    device: str = "auto",
    executor: Literal["local", "ray"] = "local",
    address: str | None = None,
    ray_cpus: int | None = None,
    train_cpus: int = 1,
    jobs: int | None = None,
    progress: bool = True,
) -> None:
    """Train a skill library: a policy per primitive spec (demonstrations generated) or dataset directory.

    Each skill's run directory is OUT/policies/<spec or dataset name> (its demonstrations: OUT/data/...). A rerun
    skips finished skills and resumes interrupted ones. Skills train side by side, one a core (--jobs), or as Ray
    tasks (--executor ray).

    Args:
        specs: Primitive specs (e.g. reach+x circle-yz) or dataset directories (copied, named by their folder).
        out: The library's directory.
        preset: The reproduce preset whose demonstrations, model and training steps each skill gets.
        steps: Training steps instead of the preset's.
        device: auto (cuda, then mps, then cpu), cpu, cuda, ...
        executor: local (this machine, --jobs skills at once) or ray (in parallel as Ray tasks).
        address: The Ray cluster to use (host:port from `ray start --head`, or auto); default: a local Ray.
        ray_cpus: CPUs of the local Ray (default: all cores).
        train_cpus: CPUs and torch threads per training task on Ray without a GPU.
        jobs: Stages at once on the local executor, one torch thread each (default: one a core on a CPU, 1 on a GPU;
            1: one after another in this process).
        progress: Show progress bars inside the stages.
    """
    from motioncomp.commands.outputs import hold_outputs
    from motioncomp.study.skills import check_train_many

    hold_outputs([("--out", out)], lambda: check_train_many(specs, out))  # a stage cache, as reproduce's
    from motioncomp.study.skills import train_many as run

    result = run(specs, out, preset, steps, device, executor, address, ray_cpus, train_cpus, progress, jobs=jobs)
    ran = sum(s == "ran" for s in result["stages"].values())
    print(f"{len(result['runs'])} skills in {out}/policies; {ran} stages ran, "
          f"{len(result['stages']) - ran} reused, {result['seconds']:.1f} s")


COMMANDS = {"toy2d": toy2d, "reproduce": reproduce, "train-many": train_many}
