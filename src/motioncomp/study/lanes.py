"""Stages side by side on one machine: each in a forked process with one thread.

The local executor's parallel mode (:class:`ForkLanes`, a :class:`~motioncomp.study.scheduler.Backend`).
``jobs`` lanes run at once, each stage in a child forked from this process (so it sees the planned
pipeline as it is, with no pickling) with one torch thread (GNU OpenMP deadlocks in a forked child
that starts a pool of threads once its parent has had one). Every stage takes one lane, a generation
stage too, though it runs worker processes of its own: those stages are short, and one that waited for
two free lanes would wait for the end of the run. The study's networks are small, so a second
thread buys a stage little and a second lane nearly doubles the work done (docs/presets.md,
"Stages side by side"). A child reports its stage's
one-line error through a pipe; one that dies without a word (killed, out of memory) is reported
with its exit code. Each child has a process group of its own, so Ctrl-C reaches this process
only, which sends the children SIGTERM: a training saves its current step first (a second signal would
stop it at once), so the next run resumes it. Children die with this process.

Forking needs Linux; elsewhere :func:`default_jobs` is 1 and the stages run one after another.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import sys
from multiprocessing.connection import wait as wait_any
from pathlib import Path
from typing import Any, Iterable

from motioncomp.runtime.threads import usable_cores
from motioncomp.runtime.workers import guard_worker
from motioncomp.study.cache import Pipeline, execute_stage, read_record
from motioncomp.study.scheduler import Backend, one_line

GRACE_S = 30.0  # for a child to save and leave after SIGTERM, before it is killed
# Imported once here before the first fork, so that no child pays for them: torch._dynamo alone takes 2.3 s, and
# every optimizer's constructor imports it.
WARM = ("torch._dynamo", "accelerate", "torch.utils.tensorboard", "toppra", "matplotlib.pyplot",
        "motioncomp.diffusion.train", "motioncomp.data.generate")


def default_jobs(device: str) -> int:
    """Lanes for the local executor: every usable core on a CPU under Linux, else 1 (one stage at a time)."""
    if not sys.platform.startswith("linux") or not str(device).startswith("cpu"):
        return 1
    return usable_cores()


def _child(root: str, pipeline: Pipeline, key: str, h: str, resume: bool, summaries: dict, conn: Any,
           parent: int) -> None:
    os.setpgrp()  # out of the terminal's group: Ctrl-C reaches the parent only, whose SIGTERM is then the one signal
    guard_worker(parent)  # die with the parent; one thread for torch, OpenBLAS and OpenMP
    try:
        execute_stage(Path(root), pipeline.stages[key], h, resume, False, summaries)
        conn.send(None)
    except BaseException as e:  # noqa: BLE001 (every way a stage can end is reported as one line)
        conn.send(one_line(e))
    finally:
        conn.close()


def _message(conn: Any) -> str | None:
    """The child's one-line error, or None: it sent None (done) or nothing (it died; the exit code tells)."""
    try:
        return conn.recv() if conn.poll() else None
    except EOFError:  # the pipe closed without a message
        return None


class ForkLanes(Backend):
    """``jobs`` lanes of forked children with one torch thread each (see the module docstring)."""

    def __init__(self, jobs: int):
        for name in WARM:
            importlib.import_module(name)
        self.jobs = jobs
        self.ctx = multiprocessing.get_context("fork")
        self.children: dict[int, tuple[Any, Any, Pipeline, str, str]] = {}  # sentinel -> process, pipe, ...

    def fits(self, key: str, running: Iterable[str]) -> bool:
        """Whether a lane is free beside the stages ``running``."""
        return len(list(running)) < self.jobs

    def start(self, pipeline: Pipeline, key: str, h: str, resume: bool, summaries: dict[str, dict]) -> Any:
        """Fork a child that runs stage ``key``; its process sentinel is the handle."""
        mine, theirs = self.ctx.Pipe(duplex=False)
        proc = self.ctx.Process(target=_child, name=f"stage {key}", daemon=False,
                                args=(str(pipeline.root), pipeline, key, h, resume, summaries, theirs, os.getpid()))
        proc.start()
        theirs.close()
        self.children[proc.sentinel] = (proc, mine, pipeline, key, h)
        return proc.sentinel

    def wait(self, handles: list[Any]) -> list[tuple[Any, dict | None, str | None]]:
        """The children that ended, each with its stage's record or its one-line error."""
        out = []
        for handle in wait_any(handles):
            proc, conn, pipeline, key, h = self.children.pop(handle)
            error = _message(conn)
            proc.join()
            conn.close()
            rec = read_record(pipeline.root / key, h) if error is None else None
            if rec is None and error is None:
                error = f"its process died (exit code {proc.exitcode}: killed or out of memory)"
            out.append((handle, rec, error))
        return out

    def cancel(self, handles: list[Any]) -> None:
        """SIGTERM the children of ``handles`` (a training saves its step), then kill those still there."""
        procs = [self.children.pop(h)[0] for h in handles if h in self.children]
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        for proc in procs:
            proc.join(GRACE_S)
            if proc.is_alive():
                proc.kill()
                proc.join()
