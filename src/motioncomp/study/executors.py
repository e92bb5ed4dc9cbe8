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
from typing import Any, Iterable, Literal

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.cache import Pipeline, Stage, execute_stage
from motioncomp.study.lanes import ForkLanes, default_jobs
from motioncomp.study.raycluster import check_cluster_storage, import_ray, probe_address, start_ray
from motioncomp.study.scheduler import Backend, one_line, run_ready  # noqa: F401 (one_line: re-exported)

EXECUTORS = ("local", "ray")
GENERATION_PREFIXES = ("data/", "gt/")  # stages that run worker processes of their own
ExecutorName = Literal["local", "ray"]
DEVICE_PREFIXES = ("samples/", "fewshot/")  # stages that run policies on the study's device
SHARED_GPU = 0.25  # of one GPU for such a stage on CUDA: Ray hides the GPUs from a task that asks for none


class LocalExecutor:
    """Runs the stages on this machine: one after another in this process (``jobs`` 1), or ``jobs`` at once in
    forked processes of one torch thread each (:mod:`motioncomp.study.lanes`)."""

    device: str = "cpu"  # unused: the stages run wherever this process runs

    def __init__(self, jobs: int = 1):
        if jobs <= 0:
            raise MotioncompError(f"--jobs must be > 0, got {jobs}")
        self.jobs = jobs

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def run(self, pipeline: Pipeline, tags: dict[str, str]) -> dict[str, dict]:
        """Run (or reuse) the stages named by ``tags``: in order, or side by side where the dependencies allow."""
        if self.jobs == 1:
            return pipeline.run_in_order(tags)
        return run_ready(pipeline, tags, ForkLanes(self.jobs))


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
        return run_ready(pipeline, tags, _RayTasks(self))


class _RayTasks(Backend):
    """The scheduler's backend on Ray: one task a stage, Ray's resources decide what runs at once."""

    def __init__(self, executor: RayExecutor):
        self.ex, self.ray = executor, import_ray()
        self.task = self.ray.remote(max_retries=0)(_run_remote)

    def fits(self, key: str, running: Iterable[str]) -> bool:
        """Always: Ray queues a task until its resources are free."""
        return True

    def start(self, pipeline: Pipeline, key: str, h: str, resume: bool, summaries: dict[str, dict]) -> Any:
        """Submit stage ``key`` as a Ray task with its resource request."""
        st, ex = pipeline.stages[key], self.ex
        resources, threads = stage_resources(st, ex.device, ex.train_cpus, ex.gen_cpus)
        return self.task.options(**resources).remote(str(pipeline.root), st, h, resume, pipeline.progress, summaries,
                                                     threads)

    def wait(self, handles: list[Any]) -> list[tuple[Any, dict | None, str | None]]:
        """The first task to end, with its record or its one-line error."""
        ready, _ = self.ray.wait(handles, num_returns=1)
        out = []
        for ref in ready:
            try:
                out.append((ref, self.ray.get(ref), None))
            except Exception as e:  # the stage's own error or its worker's death, reported per stage
                out.append((ref, None, one_line(e)))
        return out

    def cancel(self, handles: list[Any]) -> None:
        """Cancel the tasks still running."""
        for ref in handles:
            self.ray.cancel(ref, force=True)


def make_executor(name: str, address: str | None = None, cpus: int | None = None, device: str = "cpu",
                  train_cpus: int = 1, gen_cpus: int = 1, root: Path | None = None, jobs: int | None = None,
                  threads: int | None = None) -> LocalExecutor | RayExecutor:
    """The executor called ``name`` (``local`` or ``ray``); a context manager that starts and stops Ray.

    ``local``: ``jobs`` stages at once in processes of one torch thread (None: one a usable core on a CPU under
    Linux, :func:`~motioncomp.study.lanes.default_jobs`; 1, and whenever ``threads`` is given: in this process).
    """
    if name == "local":
        if address is not None:
            raise MotioncompError("--address needs --executor ray")
        if jobs is not None and jobs > 1 and threads is not None:
            raise MotioncompError("--threads sets the threads of stages run one after another: pass --jobs 1 with it "
                                  "(side by side, each stage has one thread)")
        jobs = (1 if threads is not None else default_jobs(device)) if jobs is None else jobs
        return LocalExecutor(jobs)
    if jobs is not None:
        raise MotioncompError("--jobs needs --executor local (Ray decides what runs at once)")
    if name == "ray":
        return RayExecutor(address, cpus, device, train_cpus, gen_cpus, root)
    raise MotioncompError(f"unknown executor '{name}' (valid: {', '.join(EXECUTORS)})")
