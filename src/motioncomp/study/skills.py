"""``train-many``: a skill library, one trained policy per primitive spec or dataset directory, on the study's executors.

Each skill is the study's own pair of cached stages (:meth:`Study.dataset` and
:meth:`Study.policy`): ``DIR/data/<spec>`` holds its demonstrations and ``DIR/policies/<spec>``
is its run directory (what ``sample``, ``compose`` and ``execute`` read). A dataset directory
(``episodes.npz`` + ``meta.json``, e.g. from ``motioncomp import``) is copied into
``DIR/data/<its name>`` instead of generated, keyed on a hash of its files, so a changed dataset
retrains its skill. The sizes come from a
reproduce preset (demonstrations, model, steps), optionally with other training steps. Stages
are cached like the study's, so a rerun skips every finished skill, resumes an interrupted
training and regenerates only what is missing; with ``--executor ray`` the skills train in
parallel.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_bytes
from motioncomp.study import layout
from motioncomp.study.cache import Pipeline, Stage, StageContext
from motioncomp.study.executors import make_executor
from motioncomp.study.plan import Study
from motioncomp.study.presets import ReproducePreset, get_preset
from motioncomp.study.stagecode import stage_code
from motioncomp.trajectories import EPISODES_FILE, META_FILE, load_trajectories

DATASET_FILES = (EPISODES_FILE, META_FILE)


class SkillStudy(Study):
    """A :class:`Study` whose datasets may be given: ``sources`` maps a skill name to a dataset directory."""

    def __init__(self, pipeline: Pipeline, preset: ReproducePreset, device: str, sources: dict[str, Path]):
        super().__init__(pipeline, preset, device)
        self.sources = sources

    def dataset(self, spec: str) -> str:
        """The demonstrations of skill ``spec``: a copy of its given dataset directory, else generated."""
        if spec not in self.sources:
            return super().dataset(spec)
        src = self.sources[spec]
        cfg = {"files": _files_hash(src), "code": stage_code("data")}  # the content, wherever it lies

        def run(ctx: StageContext) -> dict:
            for name in DATASET_FILES:
                atomic_write_bytes(ctx.dir / name, (src / name).read_bytes())
            return {"source": str(src), "n": len(load_trajectories(ctx.dir))}

        return self.pipeline.add(Stage(layout.dataset_key(spec), f"copy {src}", cfg, run))


def _files_hash(src: Path) -> str:
    h = hashlib.sha256()
    for name in DATASET_FILES:
        h.update((src / name).read_bytes())
    return h.hexdigest()[:16]


def _is_dataset(path: Path) -> bool:
    return all((path / name).is_file() for name in DATASET_FILES)


def skill_sources(specs: list[str]) -> dict[str, Path]:
    """The specs that are dataset directories, by skill name (the directory's name); one-line errors for clashes."""
    sources: dict[str, Path] = {}
    primitives = {spec for spec in specs if not _is_dataset(Path(spec))}
    for spec in specs:
        path = Path(spec)
        if _is_dataset(path):
            real = path.resolve()  # the same directory given twice (data_a, ./data_a) is one skill
            if sources.get(path.name, real) != real or path.name in primitives:
                raise MotioncompError(f"two skills would be called '{path.name}': rename one dataset directory")
            sources[path.name] = real
    return sources


def check_train_many(specs: list[str], out: Path) -> None:
    """``motioncomp train-many``: OUT is new, empty or an earlier library (its stage cache), and apart from every
    dataset directory among ``specs``; the specs parse and their skill names do not clash."""
    from motioncomp.commands.outputs import STUDY, check_apart, check_out

    check_apart([("SPEC", Path(spec)) for spec in specs if _is_dataset(Path(spec))], [("--out", out)])
    check_out(out, STUDY, reuse=True, name="train-many library")
    _check_args(specs, None)


def plan_skills(pipeline: Pipeline, specs: list[str], preset: str, device: str,
                steps: int | None = None) -> dict[str, str]:
    """Plan the dataset and policy stage of every spec (or dataset dir) into ``pipeline``; returns spec -> policy key."""
    if not specs:
        raise MotioncompError("train-many needs at least one primitive spec")
    if steps is not None and steps <= 0:
        raise MotioncompError(f"--steps must be > 0, got {steps}")
    p = get_preset(preset)
    if steps is not None:
        p = dataclasses.replace(p, train_steps=steps)
    sources = skill_sources(specs)
    names = {spec: Path(spec).name if _is_dataset(Path(spec)) else spec for spec in dict.fromkeys(specs)}
    study = SkillStudy(pipeline, p, device, sources)
    return {spec: study.policy(name) for spec, name in names.items()}


def _check_args(specs: list[str], steps: int | None) -> None:
    from motioncomp.data.spec import parse_spec

    if steps is not None and steps <= 0:
        raise MotioncompError(f"--steps must be > 0, got {steps}")
    skill_sources(specs)  # name clashes
    for spec in specs:
        if not _is_dataset(Path(spec)):
            parse_spec(spec)  # a one-line error for a bad spec, before any stage runs


def train_many(specs: list[str], out: str | Path, preset: str = "quick", steps: int | None = None,
               device: str = "auto", executor: str = "local", address: str | None = None,
               ray_cpus: int | None = None, train_cpus: int = 1, progress: bool = True, log=None,
               jobs: int | None = None) -> dict:
    """Generate and train one policy per spec of ``specs`` under ``out`` (resumable); returns the run dirs.

    ``preset`` (a reproduce preset) sets the demonstrations, the model and the training steps
    (``steps`` overrides them); ``executor``, ``address``, ``ray_cpus``, ``train_cpus`` and ``jobs`` are
    :func:`motioncomp.study.reproduce.reproduce`'s.
    """
    from motioncomp.runtime.device import resolve_device

    _check_args(specs, steps)
    t0 = time.perf_counter()
    dev = str(resolve_device(device))
    pipeline = Pipeline(Path(out), progress=progress, log=log)
    runner = make_executor(executor, address, ray_cpus, dev, train_cpus, get_preset(preset).gen_workers, Path(out),
                           jobs)
    with runner:  # Ray connects (or fails) before the planning
        keys = plan_skills(pipeline, specs, preset, dev, steps)
        pipeline.run(list(keys.values()), executor=runner)
    return {"runs": {spec: str(Path(out) / key) for spec, key in keys.items()}, "stages": dict(pipeline.status),
            "seconds": time.perf_counter() - t0}
