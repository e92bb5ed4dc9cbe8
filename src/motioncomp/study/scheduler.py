"""The dependency loop every parallel executor shares: start each stage once its dependencies are done.

:func:`run_ready` walks the stages of one ``Pipeline.run`` call: a stage with a matching record is
reused, a stage whose dependency failed is blocked, and every other one is handed to a
:class:`Backend` (Ray tasks, or forked processes on this machine) as soon as its dependencies are
done and the backend has room for it, training stages and their inputs first (they are the longest). A stage that
raises is logged with its name and one line; the stages that do not depend on it still run, and
the call then fails with one line naming the failed stages (a rerun continues from the cache).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Iterable

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.cache import Pipeline, resumes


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


class Backend(ABC):
    """Where the scheduled stages run: ``start`` one, ``wait`` for some to end, ``cancel`` the rest."""

    @abstractmethod
    def fits(self, key: str, running: Iterable[str]) -> bool:
        """Whether stage ``key`` may start beside the stages ``running`` (the backend's room)."""

    @abstractmethod
    def start(self, pipeline: Pipeline, key: str, h: str, resume: bool, summaries: dict[str, dict]) -> Any:
        """Start stage ``key`` of hash ``h`` (resuming its partial output or not; its dependencies' summaries
        given); returns a handle for :meth:`wait`."""

    @abstractmethod
    def wait(self, handles: list[Any]) -> list[tuple[Any, dict | None, str | None]]:
        """Block until at least one of ``handles`` ends; ``(handle, record, None)`` or ``(handle, None, error)``."""

    @abstractmethod
    def cancel(self, handles: list[Any]) -> None:
        """Stop the stages of ``handles`` (an interrupt or an error of this process)."""


def _priority(pipeline: Pipeline, keys: list[str]):
    """Sort key: what the training stages need, then the trainings (the longest stages), then the rest, the
    costliest first (a stage's ``meta["cost"]``, a relative estimate; 0 without), then in planning order. Inputs
    come before the trainings, so a generation stage, which takes several lanes, is not held up by a training."""
    order = {k: i for i, k in enumerate(keys)}
    training = [k for k in keys if pipeline.stages[k].resumable]
    first = set(training) | {d for k in training for d in pipeline.closure([k])}

    def key_of(key: str) -> tuple:
        st = pipeline.stages[key]
        return key not in first, st.resumable, -float(st.meta.get("cost", 0)), order[key]

    return key_of


def run_ready(pipeline: Pipeline, tags: dict[str, str], backend: Backend) -> dict[str, dict]:
    """Run (or reuse) the stages ``tags`` names on ``backend``, each as soon as it can; returns their records."""
    records: dict[str, dict] = {}
    failed: dict[str, str] = {}
    blocked: set[str] = set()
    todo: list[str] = []
    for key, tag in tags.items():
        rec = pipeline.record(key)
        if rec is not None:
            pipeline.reuse(key, tag)
            records[key] = rec
        else:
            todo.append(key)
    todo.sort(key=_priority(pipeline, list(tags)))
    running: dict[Any, str] = {}
    try:
        while todo or running:
            for key in list(todo):
                deps = pipeline.stages[key].deps
                if any(d in failed or d in blocked for d in deps):
                    todo.remove(key)
                    blocked.add(key)
                elif all(d in records for d in deps) and backend.fits(key, running.values()):
                    todo.remove(key)
                    summaries = {d: records[d].get("summary") or {} for d in deps}
                    h = pipeline.hash(key)
                    resume = resumes(pipeline.root, pipeline.stages[key], h)
                    pipeline.begin(pipeline.stages[key], h, tags[key], resume)
                    running[backend.start(pipeline, key, h, resume, summaries)] = key
            if not running:
                break
            for handle, rec, error in backend.wait(list(running)):
                key = running.pop(handle)
                if rec is not None:
                    records[key] = rec
                    pipeline.finish(rec, tags[key])
                else:
                    failed[key] = error or "failed"
                    pipeline.fail(key, tags[key], failed[key])
    finally:
        if running:
            backend.cancel(list(running))
    if failed:
        names = "; ".join(f"'{pipeline.stages[k].label}': {err}" for k, err in failed.items())
        raise MotioncompError(f"{len(failed)} stage(s) failed ({names}); {len(blocked)} stage(s) depending on them "
                              f"did not run; the others finished: rerun to continue from the cache")
    return {k: records[k] for k in tags}
