"""Cached stages: each writes one directory, and is skipped when its recorded config still matches.

A :class:`Stage` owns the directory ``root/key``. Its identity is a hash of its config (a
JSON-able dict of everything that determines the output) and of the hashes of the stages it
depends on, so a change upstream invalidates everything downstream. After a stage succeeds,
``stage.json`` records the hash, the config, a summary and the seconds it took; a later run with
the same hash reuses the directory as it is. While a stage runs, ``.pending.json`` holds its hash:
after an interruption a ``resumable`` stage (training) is handed its partial output back when the
hash matches, any other stage is started from an empty directory.

Configs hold settings and code: a stage puts :func:`code_hash` of the modules it runs into its
config (syntax trees with docstrings removed, so comments, docstrings and formatting do not
count; :mod:`motioncomp.study.codehash`), so a change to the code reruns exactly the stages whose code changed and everything
downstream of them.

Every stage start and finish is appended to ``root/stages.jsonl``, and a line per stage, with
the overall count, goes to the log: ``[3/17] train reach+x ...``. Stages run in this process, in
planning order, or through an executor (:mod:`motioncomp.study.executors`: Ray tasks in
parallel); either way each runs through :func:`execute_stage`.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_json
from motioncomp.runtime.files import json_default as _json_default
from motioncomp.study.codehash import code_hash, source_hash  # noqa: F401 (re-exported: stages import them here)

STAGE_FILE = "stage.json"
PENDING_FILE = ".pending.json"
LOG_FILE = "stages.jsonl"


def config_hash(obj: Any) -> str:
    """A short stable hash of a JSON-able object (keys sorted)."""
    text = json.dumps(obj, sort_keys=True, default=_json_default, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass
class StageContext:
    """What a running stage sees: its directory, whether it resumes, and its dependencies' outputs."""

    dir: Path
    root: Path
    resume: bool
    progress: bool
    summaries: dict[str, dict]

    def path(self, key: str) -> Path:
        """The directory of stage ``key``."""
        return self.root / key

    def summary(self, key: str) -> dict:
        """The summary that stage ``key`` returned (read from its ``stage.json``)."""
        return self.summaries[key]

    def rel(self, path: Path) -> str:
        """``path`` relative to the root (how the report refers to files)."""
        return str(Path(path).relative_to(self.root))


@dataclass
class Stage:
    """One cached unit of work writing ``root/key``; ``run(ctx)`` returns a JSON-able summary."""

    key: str
    label: str
    config: dict
    run: Callable[[StageContext], dict | None]
    deps: tuple[str, ...] = ()
    resumable: bool = False
    meta: dict = field(default_factory=dict)  # free-form, not hashed (e.g. which experiment uses it)


def _read(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def read_record(d: Path, h: str) -> dict | None:
    """The ``stage.json`` in stage directory ``d`` if it exists and records hash ``h``, else None."""
    rec = _read(Path(d) / STAGE_FILE)
    return rec if rec is not None and rec.get("hash") == h else None


class Pipeline:
    """Runs stages in order under ``root``, reusing those whose hash matches their record."""

    def __init__(self, root: Path, progress: bool = True, log: Callable[[str], None] | None = None):
        self.root = Path(root)
        self.progress = progress
        self.log = log if log is not None else (lambda s: print(s, file=sys.stderr, flush=True))
        self.stages: dict[str, Stage] = {}
        self.status: dict[str, str] = {}

    # -- planning ------------------------------------------------------------------------------
    def add(self, stage: Stage) -> str:
        """Register ``stage`` (idempotent for an identical config); returns its key."""
        old = self.stages.get(stage.key)
        if old is not None:
            if config_hash(old.config) != config_hash(stage.config) or old.deps != stage.deps:
                raise MotioncompError(f"stage '{stage.key}' planned twice with different configs")
            return stage.key
        missing = [d for d in stage.deps if d not in self.stages]
        if missing:
            raise MotioncompError(f"stage '{stage.key}' depends on unplanned stages {missing}")
        if any(stage.key.startswith(k + "/") or k.startswith(stage.key + "/") for k in self.stages):
            raise MotioncompError(f"stage '{stage.key}' would nest inside another stage's directory")
        self.stages[stage.key] = stage
        return stage.key

    def hash(self, key: str) -> str:
        """The hash of stage ``key``: its config plus its dependencies' hashes."""
        st = self.stages[key]
        return config_hash({"config": st.config, "deps": {d: self.hash(d) for d in st.deps}})

    def closure(self, keys: Iterable[str]) -> list[str]:
        """``keys`` and everything they depend on, in planning order."""
        need: set[str] = set()

        def visit(k: str) -> None:
            if k not in need:
                need.add(k)
                for d in self.stages[k].deps:
                    visit(d)

        for k in keys:
            visit(k)
        return [k for k in self.stages if k in need]

    def record(self, key: str) -> dict | None:
        """The ``stage.json`` of ``key`` if it exists AND matches the current hash, else None."""
        return read_record(self.root / key, self.hash(key))

    # -- running -------------------------------------------------------------------------------
    def _append_log(self, **entry) -> None:
        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.root / LOG_FILE, "a") as f:
            f.write(json.dumps({"time": round(time.time(), 3), **entry}, default=_json_default) + "\n")

    def run(self, keys: Iterable[str] | None = None, start: int = 0, total: int | None = None,
            executor: Any = None) -> dict[str, dict]:
        """Run (or reuse) the stages ``keys`` (default: all) and their dependencies; returns the records.

        Progress lines count from ``start + 1`` to ``total`` (default: the number of stages run).
        ``executor`` (an object with ``run(pipeline, tags)``, see :mod:`motioncomp.study.executors`)
        runs them instead of this process, in parallel where it can.
        """
        order = self.closure(self.stages if keys is None else keys)
        total = start + len(order) if total is None else total
        tags = {k: f"[{i}/{total}] {self.stages[k].label}" for i, k in enumerate(order, start=start + 1)}
        return self.run_in_order(tags) if executor is None else executor.run(self, tags)

    def run_in_order(self, tags: dict[str, str]) -> dict[str, dict]:
        """Run (or reuse) the stages ``tags`` names, one after another in this process (their log tags as values)."""
        records: dict[str, dict] = {}
        summaries: dict[str, dict] = {}
        for key, tag in tags.items():
            st = self.stages[key]
            h = self.hash(key)
            rec = self.record(key)
            if rec is not None:
                self.reuse(key, tag)
            else:
                rec = self._execute(st, h, tag, summaries)
            records[key] = rec
            summaries[key] = rec.get("summary") or {}
        return records

    def _execute(self, st: Stage, h: str, tag: str, summaries: dict[str, dict]) -> dict:
        resume = resumes(self.root, st, h)
        self.begin(st, h, tag, resume)
        rec = execute_stage(self.root, st, h, resume, self.progress,
                            {k: summaries[k] for k in st.deps if k in summaries})
        self.finish(rec, tag)
        return rec

    def begin(self, st: Stage, h: str, tag: str, resume: bool) -> None:
        """Log and record that stage ``st`` starts (an executor calls it before running the stage)."""
        self.log(f"{tag} ..." + (" (resuming)" if resume else ""))
        self._append_log(stage=st.key, status="started", hash=h, resume=resume)

    def finish(self, rec: dict, tag: str) -> None:
        """Log and record that the stage of record ``rec`` ran."""
        self.status[rec["key"]] = "ran"
        self.log(f"{tag}: done in {rec['seconds']:.1f} s")
        self._append_log(stage=rec["key"], status="ran", hash=rec["hash"], seconds=rec["seconds"])

    def fail(self, key: str, tag: str, error: str) -> None:
        """Log and record that stage ``key`` raised ``error`` (one line)."""
        self.status[key] = "failed"
        self.log(f"{tag}: FAILED: {error}")
        self._append_log(stage=key, status="failed", hash=self.hash(key), error=error)

    def reuse(self, key: str, tag: str) -> None:
        """Log and record that stage ``key`` is reused from its record."""
        self.status[key] = "reused"
        self.log(f"{tag}: reused")
        self._append_log(stage=key, status="reused", hash=self.hash(key))


def resumes(root: Path, st: Stage, h: str) -> bool:
    """Whether stage ``st`` (hash ``h``) resumes its partial output: resumable, and interrupted with this hash."""
    pending = _read(Path(root) / st.key / PENDING_FILE)
    return st.resumable and pending is not None and pending.get("hash") == h


def execute_stage(root: Path, st: Stage, h: str, resume: bool, progress: bool, summaries: dict[str, dict]) -> dict:
    """Run stage ``st`` into ``root/key`` and write its ``stage.json``; returns that record.

    Any executor runs a stage through this function, in whichever process: the directory is
    emptied unless the stage resumes, ``.pending.json`` (hash, host and process id) marks it as
    running until the record is written, and every file is written atomically, so a process
    killed mid-stage leaves a stage that the next run redoes or resumes.
    """
    import os
    import socket

    d = Path(root) / st.key
    if d.exists() and not resume:
        shutil.rmtree(d)
    d.mkdir(parents=True, exist_ok=True)
    atomic_write_json(d / PENDING_FILE, {"hash": h, "key": st.key, "host": socket.gethostname(), "pid": os.getpid()})
    started, t0 = time.time(), time.perf_counter()
    ctx = StageContext(dir=d, root=Path(root), resume=resume, progress=progress, summaries=summaries)
    summary = st.run(ctx) or {}
    seconds = time.perf_counter() - t0
    rec = {"key": st.key, "label": st.label, "hash": h, "config": st.config, "deps": list(st.deps),
           "summary": summary, "seconds": round(seconds, 3), "started_at": round(started, 3),
           "finished": time.strftime("%Y-%m-%dT%H:%M:%S")}
    atomic_write_json(d / STAGE_FILE, rec)
    (d / PENDING_FILE).unlink(missing_ok=True)
    return rec
