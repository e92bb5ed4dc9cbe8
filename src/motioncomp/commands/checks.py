"""Argument checks of each command, run before any heavy import: bad input fails in a fraction of a second.

Each ``check_<command>`` raises a one-line :class:`~motioncomp.runtime.errors.MotioncompError` naming the
offending flag; the rules themselves (seeds and counts, output paths, memory) are in
:mod:`motioncomp.runtime.values`, :mod:`motioncomp.commands.outputs` and :mod:`motioncomp.runtime.resources`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.resources import (bootstrap_bytes, check_memory, demonstrations_bytes, sampling_bytes,
                                          trajectory_bytes)
from motioncomp.commands.outputs import (EXECUTION, RUN, TOY2D, VIDEO, check_apart, check_out, output_kind,
                                         trajectory_kind)
from motioncomp.runtime.values import check_finite, check_positive, check_seed, check_threads, warn

FLOAT32_MAX = 3.4028234663852886e38


def obs_input(obs: str) -> Path | None:
    """The file or directory an ``--obs`` spec reads (``data:DIR``, ``FILE.npy``); None for ``home``."""
    if obs.startswith("data:"):
        return Path(obs[len("data:"):])
    return Path(obs) if obs.endswith(".npy") else None


def check_generate(out: Path, n: int | None, seed: int, dt: float, horizon: int, workers: int,
                   overwrite: bool, q0: Path | None = None) -> None:
    """``motioncomp generate``: OUT (apart from --q0), --n, --seed, --dt, --horizon, --workers and the memory
    it would take."""
    check_apart([("--q0", q0)], [("--out", out)])
    check_out(out, trajectory_kind(out), overwrite)
    check_seed(seed)
    check_positive(n, "--n", allow_none=True)
    check_positive(horizon, "--horizon")
    check_positive(workers, "--workers")
    check_finite(dt, "--dt", positive=True)
    if n is not None:
        check_memory(demonstrations_bytes(n, horizon, workers), f"--n {n} --horizon {horizon}")


def check_plot(out: Path, max_paths: int | None, overwrite: bool, path: Path | None = None,
               scene: Path | None = None) -> None:
    """``motioncomp plot``: OUT is a .png that may be written (apart from the input PATH and the --scene file),
    --max-paths >= 1."""
    if Path(out).suffix.lower() != ".png":
        raise MotioncompError(f"--out {out}: the figure is a PNG, name it *.png")
    check_apart([("PATH", path), ("--scene", scene)], [("--out", out)])
    check_out(out, "PNG figure", overwrite)
    check_positive(max_paths, "--max-paths", allow_none=True)


def check_evaluate(json: Path | None, bootstrap: int, seed: int, level: float, gamma: float,
                   overwrite: bool, inputs: tuple[Path, ...] = (), scene: Path | None = None) -> None:
    """``motioncomp evaluate``: --json (apart from the inputs A and B and the --scene file), --bootstrap, --seed,
    --level, --gamma."""
    if json is not None:
        if Path(json).suffix.lower() != ".json":
            raise MotioncompError(f"--json {json}: name the result file *.json")
        check_apart([*((name, p) for name, p in zip("AB", inputs)), ("--scene", scene)], [("--json", json)])
        check_out(json, "JSON file", overwrite, flag="--json")
    check_positive(bootstrap, "--bootstrap", minimum=0)
    check_seed(seed)
    check_finite(gamma, "--gamma", positive=True)
    if not 0.0 < level < 1.0:
        raise MotioncompError(f"--level must lie strictly between 0 and 1, got {level}")


def check_bootstrap_memory(bootstrap: int, m: int, n: int) -> None:
    """One-line error if ``bootstrap`` replicates over sets of m and n trajectories cannot fit in memory."""
    check_memory(bootstrap_bytes(bootstrap, m, n), f"--bootstrap {bootstrap} over {m} and {n} trajectories",
                 "use fewer replicates")


def check_train(data: Path, out: Path, seed: int, steps: int | None, resume: bool, overwrite: bool, *,
                batch_size: int | None = None, threads: int | None = None, lr: float | None = None,
                device: str = "auto") -> None:
    """``motioncomp train``: OUT (a run dir: new, --resume or --overwrite), --seed, --steps, and DATA loads."""
    if resume and overwrite:
        raise MotioncompError("--resume and --overwrite exclude each other: continue the run, or start it again")
    if output_kind(out) == RUN and not (resume or overwrite):
        raise MotioncompError(f"{out} already holds a run: pass --resume to continue it, or --overwrite to start again")
    check_apart([("DATA_DIR", data)], [("--out", out)])
    check_out(out, RUN, overwrite or resume)
    if resume and not (Path(out) / "train_state.pt").is_file():
        raise MotioncompError(f"nothing to resume: no train_state.pt in {out}")
    check_seed(seed)
    check_positive(steps, "--steps", allow_none=True)
    check_device_name(device)
    check_positive(batch_size, "--batch-size", allow_none=True)
    check_threads(threads)
    if batch_size is not None:  # a lower bound: each sample holds at least two 7-joint states (and their ee)
        check_memory(trajectory_bytes(batch_size, 2), f"--batch-size {batch_size}")
    if lr is not None:
        check_finite(lr, "--lr", positive=True)
        if lr > FLOAT32_MAX:
            raise MotioncompError(f"--lr must fit in float32 (at most {FLOAT32_MAX:.3g}), got {lr}")
    from motioncomp.trajectories import load_trajectories  # numpy only: a bad dataset fails before torch loads

    load_trajectories(data)


def check_sampling(out: Path, n: int, seed: int, steps: int | None, overwrite: bool, runs: list[Path],
                   device: str, obs: str, weights_from: Path | None = None, particles: int | None = None,
                   scene: Path | None = None) -> None:
    """``motioncomp sample`` and ``compose``: OUT (apart from every input, the --scene file too), --n, --seed, --steps, --device,
    --smc.particles, each run's config.json, the memory it would take and --obs."""
    from motioncomp.diffusion.run_config import interrupted_note, read_config  # json only: no torch

    check_apart([*(("RUN_DIR", r) for r in runs), ("--obs", obs_input(obs)), ("--weights-from", weights_from),
                 ("--scene", scene)], [("--out", out)])
    check_out(out, trajectory_kind(out), overwrite)
    check_positive(n, "--n")
    check_seed(seed)
    check_positive(steps, "--steps", allow_none=True)
    check_device_name(device)
    check_positive(particles, "--smc.particles", allow_none=True)
    configs = [read_config(run) for run in runs]
    for run, config in zip(runs, configs):
        if (note := interrupted_note(config, run)) is not None:
            warn(note)
    if configs:
        what = f"sampling --n {n}" + (f" --smc.particles {particles}" if particles else "")
        check_memory(sampling_bytes(n, configs[0]["model"], len(configs), particles or 1), what,
                     "sample in smaller batches")
    from motioncomp.sampling.obs import resolve_obs  # numpy and the robot model, no torch

    resolve_obs(obs, n, seed, dof=configs[0]["model"]["dof"] if configs else 7)


def check_device_name(device: str) -> None:
    """Errors that need no torch: an MPS device off macOS (torch checks every other device)."""
    if device.split(":")[0] == "mps" and sys.platform != "darwin":
        raise MotioncompError(f"device '{device}' is not available on this machine (MPS is macOS only; "
                              "use --device auto or cpu)")


def check_toy2d(out: Path, n: int, seed: int, overwrite: bool) -> None:
    """``motioncomp toy2d``: OUT (its own output dir; the toy reads no input), --n, --seed."""
    check_out(out, TOY2D, overwrite)
    check_positive(n, "--n", minimum=2)
    check_seed(seed)
    check_memory(trajectory_bytes(n, 1, dof=2, extra=0) * 8, f"--n {n}")  # samples, noise and the sampler's state


def check_fit(out: Path, seed: int, overwrite: bool, fewshot_out: Path | None, runs: tuple[Path, ...] = (),
              demos: Path | None = None) -> None:
    """``motioncomp fit``: OUT is a .json file it may write, the seed valid, the few-shot run (when asked for) new,
    both apart from the policies and the demonstrations and from each other."""
    check_seed(seed)
    if Path(out).suffix != ".json":
        raise MotioncompError(f"--out must be a .json file, got {out}")
    check_apart([*(("POLICY", r) for r in runs), ("--demos", demos)], [("--out", out), ("--fewshot-out", fewshot_out)])
    check_out(out, "JSON file", overwrite)
    if fewshot_out is not None:
        check_out(fewshot_out, RUN, overwrite, flag="--fewshot-out")


def check_bench(out: Path, json: Path | None, overwrite: bool, reproduce_dir: Path | None = None,
                levels: tuple[int, ...] = (100,), max_levels: int = 100) -> None:
    """``motioncomp bench``: OUT is a Markdown file (new, or one it adds a section to), --json a .json file,
    neither of them in the --reproduce-dir it reads; --levels one or more counts in [1, ``max_levels``] (the
    benchmark policies' T)."""
    if not levels or any(isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= max_levels for k in levels):
        raise MotioncompError(f"--levels must be one or more whole numbers in [1, {max_levels}], got {list(levels)}")
    if len(set(levels)) != len(levels):
        twice = sorted({k for k in levels if list(levels).count(k) > 1})
        raise MotioncompError(f"--levels names {', '.join(map(str, twice))} more than once: give each level count once")
    if Path(out).suffix.lower() != ".md":
        raise MotioncompError(f"--out {out}: the benchmarks are Markdown, name the file *.md")
    check_apart([("--reproduce-dir", reproduce_dir)], [("--out", out), ("--json", json)])
    check_out(out, "Markdown file", reuse=True)
    if json is not None:
        if Path(json).suffix.lower() != ".json":
            raise MotioncompError(f"--json {json}: name the file *.json")
        check_out(json, "JSON file", overwrite, flag="--json")


def check_execute(input: Path, out: Path, json: Path | None, video: Path | None, overwrite: bool,
                  video_count: int = 1, scene: Path | None = None) -> None:
    """``motioncomp execute``: OUT a .npz, --json a .json, --video a .mp4, each new (or, with --overwrite, one of
    its own kind), apart from INPUT and the --scene file and from each other, and --video-count (whether or not --video is given); all
    before the first write."""
    check_positive(video_count, "--video-count")
    if Path(out).suffix != ".npz":
        raise MotioncompError(f"--out must be a .npz file, got {out}")
    for flag, path, suffix in (("--json", json, ".json"), ("--video", video, ".mp4")):
        if path is not None and Path(path).suffix.lower() != suffix:
            raise MotioncompError(f"{flag} {path}: name the file *{suffix}")
    check_apart([("INPUT", input), ("--scene", scene)], [("--out", out), ("--json", json), ("--video", video)])
    check_out(out, EXECUTION, overwrite)
    for flag, path, kind in (("--json", json, "JSON file"), ("--video", video, VIDEO)):
        if path is not None:
            check_out(path, kind, overwrite, flag=flag)


def check_import(source: Path, out: Path, overwrite: bool) -> None:
    """``motioncomp import``: OUT a dataset dir or .npz it may write, apart from SOURCE."""
    check_out(out, trajectory_kind(out), overwrite)
    check_apart([("SOURCE", source)], [("--out", out)])


def check_export(input: Path, out: Path) -> None:
    """``motioncomp export``: OUT apart from INPUT (what may stand at OUT is the exporter's rule)."""
    check_apart([("INPUT", input)], [("--out", out)])
