"""``train-many``: a skill library, one trained policy per primitive spec, on the study's executors.

Each skill is the study's own pair of cached stages (:meth:`Study.dataset` and
:meth:`Study.policy`): ``DIR/data/<spec>`` holds its demonstrations and ``DIR/policies/<spec>``
is its run directory (what ``sample``, ``compose`` and ``execute`` read). The sizes come from a
reproduce preset (demonstrations, model, steps), optionally with other training steps. Stages
are cached like the study's, so a rerun skips every finished skill, resumes an interrupted
training and regenerates only what is missing; with ``--executor ray`` the skills train in
parallel.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.cache import Pipeline
from motioncomp.study.executors import make_executor
from motioncomp.study.plan import Study
from motioncomp.study.presets import get_preset


def plan_skills(pipeline: Pipeline, specs: list[str], preset: str, device: str,
                steps: int | None = None) -> dict[str, str]:
    """Plan the dataset and policy stage of every spec into ``pipeline``; returns spec -> policy stage key."""
    if not specs:
        raise MotioncompError("train-many needs at least one primitive spec")
    if steps is not None and steps <= 0:
        raise MotioncompError(f"--steps must be > 0, got {steps}")
    p = get_preset(preset)
    if steps is not None:
        p = dataclasses.replace(p, train_steps=steps)
    study = Study(pipeline, p, device)
    return {spec: study.policy(spec) for spec in dict.fromkeys(specs)}


def _check_args(specs: list[str], steps: int | None) -> None:
    from motioncomp.data.spec import parse_spec

    if steps is not None and steps <= 0:
        raise MotioncompError(f"--steps must be > 0, got {steps}")
    for spec in specs:
        parse_spec(spec)  # a one-line error for a bad spec, before any stage runs


def train_many(specs: list[str], out: str | Path, preset: str = "quick", steps: int | None = None,
               device: str = "auto", executor: str = "local", address: str | None = None,
               ray_cpus: int | None = None, train_cpus: int = 1, progress: bool = True, log=None) -> dict:
    """Generate and train one policy per spec of ``specs`` under ``out`` (resumable); returns the run dirs.

    ``preset`` (a reproduce preset) sets the demonstrations, the model and the training steps
    (``steps`` overrides them); ``executor``, ``address``, ``ray_cpus`` and ``train_cpus`` are
    :func:`motioncomp.study.reproduce.reproduce`'s.
    """
    from motioncomp.runtime.device import resolve_device

    _check_args(specs, steps)
    t0 = time.perf_counter()
    dev = str(resolve_device(device))
    pipeline = Pipeline(Path(out), progress=progress, log=log)
    runner = make_executor(executor, address, ray_cpus, dev, train_cpus, get_preset(preset).gen_workers, Path(out))
    with runner:  # Ray connects (or fails) before the planning
        keys = plan_skills(pipeline, specs, preset, dev, steps)
        pipeline.run(list(keys.values()), executor=runner)
    return {"runs": {spec: str(Path(out) / key) for spec, key in keys.items()}, "stages": dict(pipeline.status),
            "seconds": time.perf_counter() - t0}
