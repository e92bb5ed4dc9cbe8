"""Executors of the stage pipeline: ``local`` (one stage after another in this process) and ``ray``.

The ray executor submits every stage whose dependencies are done as a Ray task, asking for
resources by kind: a training stage one GPU when the device is CUDA, else ``train_cpus`` CPUs
(and as many torch threads); a generation stage ``gen_cpus`` CPUs (its worker processes); on
CUDA a stage that runs policies (samples, few-shot fits) a quarter of a GPU, since Ray hides the
GPUs from a task that asks for none; any other stage one CPU and one torch thread. Every stage runs through
:func:`motioncomp.study.cache.execute_stage`, so keys, configs, hashes and files are the same
whichever executor computed a stage, and one run reuses what the other computed.

A stage that raises is logged with its name and a one-line error; the stages that do not
depend on it still run, and the run then fails with one line naming the failed stages (a rerun
continues from the cache). Ray does not retry a task whose worker died: the stage keeps its
``.pending.json`` and no record, and the next run redoes it (training resumes). A stage's
``started`` line in ``stages.jsonl`` is written when its task is submitted; its record's
``started_at`` is when it began to run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.cache import Pipeline, Stage, execute_stage, resumes
from motioncomp.study.raycluster import check_cluster_storage, import_ray, probe_address, start_ray

EXECUTORS = ("local", "ray")
ExecutorName = Literal["local", "ray"]
GENERATION_PREFIXES = ("data/", "gt/")
DEVICE_PREFIXES = ("samples/", "fewshot/")  # stages that run policies on the study's device
SHARED_GPU = 0.25  # of one GPU for such a stage on CUDA: Ray hides the GPUs from a task that asks for none


class LocalExecutor:
    """Runs the stages one after another in this process (the pipeline's own order)."""

    device: str = "cpu"  # unused: the stages run wherever this process runs

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def run(self, pipeline: Pipeline, tags: dict[str, str]) -> dict[str, dict]:
        """Run (or reuse) the stages named by ``tags`` in order; returns their records."""
        return pipeline.run_in_order(tags)


def stage_resources(st: Stage, device: str, train_cpus: int, gen_cpus: int) -> tuple[dict[str, float], int]:
    """The Ray resource request of stage ``st`` and the torch threads it runs with."""
    if st.resumable:  # a training run
        if device.startswith("cuda"):
            return {"num_cpus": 1, "num_gpus": 1}, 1
        return {"num_cpus": train_cpus}, train_cpus
    if st.key.startswith(GENERATION_PREFIXES):
        return {"num_cpus": gen_cpus}, 1
    if st.key.startswith(DEVICE_PREFIXES) and device.startswith("cuda"):
        return {"num_cpus": 1, "num_gpus": SHARED_GPU}, 1
    return {"num_cpus": 1}, 1


def _run_remote(root: str, st: Stage, h: str, resume: bool, progress: bool, summaries: dict, threads: int) -> dict:
    import torch

    torch.set_num_threads(threads)
    return execute_stage(Path(root), st, h, resume, progress, summaries)


def one_line(error: BaseException) -> str:
    """A task's error as one line: the stage's own exception, or what happened to its worker."""
    cause = getattr(error, "cause", None)
    if isinstance(cause, BaseException):
        error = cause
    name = type(error).__name__
    if name in ("WorkerCrashedError", "NodeDiedError", "OutOfMemoryError", "TaskCancelledError"):
        return f"its Ray worker died ({name}: killed, out of memory or node lost)"
    text = (str(error).strip().splitlines() or [""])[0]
    return text if isinstance(error, MotioncompError) else f"{name}: {text}"


class RayExecutor:
    """Runs the stages as Ray tasks, each as soon as its dependencies are done (see the module docstring).

    ``address``: a running cluster (``ray start --head`` prints it; None: a local Ray with ``cpus``
    CPUs). ``device``: the study's device, which decides whether training asks for a GPU.
    """

    def __init__(self, address: str | None = None, cpus: int | None = None, device: str = "cpu",
                 train_cpus: int = 1, gen_cpus: int = 1, root: Path | None = None):
        if train_cpus <= 0 or gen_cpus <= 0 or (cpus is not None and cpus <= 0):
            raise MotioncompError("--ray-cpus, --train-cpus and generation CPUs must be > 0")
        if address is not None:  # a dead address or a missing extra fails before anything is planned
            probe_address(address)
        import_ray()
        self.address, self.cpus, self.device = address, cpus, device
        self.train_cpus, self.gen_cpus, self.root = train_cpus, gen_cpus, root
        self._started = False

    def __enter__(self) -> RayExecutor:
        self._started = start_ray(self.address, self.cpus)
        ray = import_ray()
        total = int(ray.cluster_resources().get("CPU", 1))
        self.train_cpus, self.gen_cpus = min(self.train_cpus, total), min(self.gen_cpus, total)  # never infeasible
        if self.root is not None:
            check_cluster_storage(self.root)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._started:
            import_ray().shutdown()

    def run(self, pipeline: Pipeline, tags: dict[str, str]) -> dict[str, dict]:
        """Run (or reuse) the stages named by ``tags``, in parallel where the dependencies allow."""
        ray = import_ray()
        task = ray.remote(max_retries=0)(_run_remote)
        records: dict[str, dict] = {}
        failed: dict[str, str] = {}
        todo: list[str] = []
        for key, tag in tags.items():
            rec = pipeline.record(key)
            if rec is not None:
                pipeline.reuse(key, tag)
                records[key] = rec
            else:
                todo.append(key)
        running: dict[Any, str] = {}
        blocked: set[str] = set()
        try:
            while todo or running:
                for key in list(todo):
                    deps = pipeline.stages[key].deps
                    if any(d in failed or d in blocked for d in deps):
                        todo.remove(key)
                        blocked.add(key)
                    elif all(d in records for d in deps):
                        todo.remove(key)
                        running[self._submit(task, pipeline, key, tags[key], records)] = key
                if not running:
                    break
                ready, _ = ray.wait(list(running), num_returns=1)
                for ref in ready:
                    key = running.pop(ref)
                    try:
                        records[key] = ray.get(ref)
                        pipeline.finish(records[key], tags[key])
                    except Exception as e:  # the stage's own error or its worker's death, reported per stage
                        failed[key] = one_line(e)
                        pipeline.fail(key, tags[key], failed[key])
        finally:
            for ref in running:
                ray.cancel(ref, force=True)
        if failed:
            names = "; ".join(f"'{pipeline.stages[k].label}': {err}" for k, err in failed.items())
            raise MotioncompError(f"{len(failed)} stage(s) failed ({names}); {len(blocked)} stage(s) depending on them "
                                  f"did not run; the others finished: rerun to continue from the cache")
        return {k: records[k] for k in tags}

    def _submit(self, task: Any, pipeline: Pipeline, key: str, tag: str, records: dict[str, dict]) -> Any:
        st, h = pipeline.stages[key], pipeline.hash(key)
        resume = resumes(pipeline.root, st, h)
        pipeline.begin(st, h, tag, resume)
        resources, threads = stage_resources(st, self.device, self.train_cpus, self.gen_cpus)
        summaries = {d: records[d].get("summary") or {} for d in st.deps}
        return task.options(**resources).remote(str(pipeline.root), st, h, resume, pipeline.progress, summaries,
                                                threads)


def make_executor(name: str, address: str | None = None, cpus: int | None = None, device: str = "cpu",
                  train_cpus: int = 1, gen_cpus: int = 1, root: Path | None = None) -> LocalExecutor | RayExecutor:
    """The executor called ``name`` (``local`` or ``ray``); a context manager that starts and stops Ray."""
    if name == "local":
        if address is not None:
            raise MotioncompError("--address needs --executor ray")
        return LocalExecutor()
    if name == "ray":
        return RayExecutor(address, cpus, device, train_cpus, gen_cpus, root)
    raise MotioncompError(f"unknown executor '{name}' (valid: {', '.join(EXECUTORS)})")
