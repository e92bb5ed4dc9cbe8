"""Sizing a cluster from a finished run: the plan's critical path and the speed-up bound for W workers.

Each stage's time is the ``seconds`` its ``stage.json`` recorded (whichever executor ran it).
The critical path is the longest chain of dependent stages; with W workers no schedule beats
``max(critical path, total / W)``, so ``total / max(critical, total / W)`` bounds the speed-up.
Beside the bound, a greedy list schedule (a free worker takes the first ready stage in planning
order, one worker per stage) gives a speed-up that a simple scheduler such as Ray's can reach.
Both assume each stage takes on a worker what it took in the recorded run.
"""

from __future__ import annotations

import heapq
import json
from dataclasses import dataclass
from pathlib import Path

from motioncomp.study.cache import STAGE_FILE, Pipeline

WORKERS = (1, 2, 4, 8, 16)


@dataclass(frozen=True)
class PlanTimes:
    """The recorded seconds of each planned stage (``missing``: stages without a record) and the critical path."""

    seconds: dict[str, float]
    deps: dict[str, tuple[str, ...]]
    missing: tuple[str, ...]
    path: tuple[str, ...]

    @property
    def total(self) -> float:
        """The sum of every stage's seconds (one worker's time)."""
        return sum(self.seconds.values())

    @property
    def critical(self) -> float:
        """The seconds of the critical path."""
        return sum(self.seconds[k] for k in self.path)


def recorded_seconds(pipeline: Pipeline, keys: list[str]) -> tuple[dict[str, float], tuple[str, ...]]:
    """Each stage's recorded ``seconds`` under the pipeline's root (0 for the missing ones, also returned)."""
    seconds, missing = {}, []
    for key in keys:
        try:
            seconds[key] = float(json.loads((pipeline.root / key / STAGE_FILE).read_text())["seconds"])
        except (OSError, ValueError, KeyError, TypeError):
            seconds[key], missing = 0.0, [*missing, key]
    return seconds, tuple(missing)


def plan_times(pipeline: Pipeline, keys: list[str]) -> PlanTimes:
    """The recorded times of ``keys`` and their dependencies, with the longest dependency chain."""
    order = pipeline.closure(keys)
    seconds, missing = recorded_seconds(pipeline, order)
    deps = {k: pipeline.stages[k].deps for k in order}
    finish: dict[str, float] = {}
    before: dict[str, str | None] = {}
    for k in order:  # planning order is a topological order: deps are planned first
        prev = max(deps[k], key=lambda d: finish[d], default=None)
        before[k] = prev
        finish[k] = seconds[k] + (finish[prev] if prev else 0.0)
    path, k = [], max(order, key=lambda s: finish[s], default=None)
    while k is not None:
        path.append(k)
        k = before[k]
    return PlanTimes(seconds, deps, missing, tuple(reversed(path)))


def greedy_makespan(times: PlanTimes, workers: int) -> float:
    """The end time of a list schedule on ``workers`` workers: whenever a worker is free it takes the
    first ready stage in planning order (a stage is ready when its dependencies have finished)."""
    index = {k: i for i, k in enumerate(times.seconds)}
    waiting = {k: len(times.deps[k]) for k in index}
    children: dict[str, list[str]] = {k: [] for k in index}
    for k in index:
        for d in times.deps[k]:
            children[d].append(k)
    ready = [index[k] for k, n in waiting.items() if n == 0]
    heapq.heapify(ready)
    keys, running, now, free = list(index), [], 0.0, workers
    while ready or running:
        while free and ready:
            k = keys[heapq.heappop(ready)]
            heapq.heappush(running, (now + times.seconds[k], index[k]))
            free -= 1
        now, i = heapq.heappop(running)
        free += 1
        for c in children[keys[i]]:
            waiting[c] -= 1
            if waiting[c] == 0:
                heapq.heappush(ready, index[c])
    return now


def scaling_table(times: PlanTimes, workers: tuple[int, ...] = WORKERS) -> list[dict]:
    """One row per worker count: the bound on the wall time and speed-up, and the greedy schedule's."""
    rows = []
    for w in workers:
        bound = max(times.critical, times.total / w)
        greedy = greedy_makespan(times, w)
        rows.append({"workers": w, "bound_s": bound, "bound_speedup": times.total / bound if bound else 1.0,
                     "greedy_s": greedy, "greedy_speedup": times.total / greedy if greedy else 1.0})
    return rows


def format_plan(times: PlanTimes, labels: dict[str, str], rows: list[dict]) -> str:
    """The critical path and the scaling table as text."""
    head = (f"{len(times.seconds)} stages, {times.total:.1f} s of recorded compute; critical path "
            f"{times.critical:.1f} s over {len(times.path)} stages:")
    lines = [head]
    lines += [f"  {times.seconds[k]:8.1f} s  {labels[k]}" for k in times.path]
    if times.missing:
        lines.append(f"  ({len(times.missing)} stages have no recorded time and count as 0 s, e.g. {times.missing[0]})")
    lines.append("workers  bound wall (s)  bound speed-up  greedy wall (s)  greedy speed-up")
    lines += [f"{r['workers']:7d}  {r['bound_s']:14.1f}  {r['bound_speedup']:14.2f}  {r['greedy_s']:15.1f}  "
              f"{r['greedy_speedup']:15.2f}" for r in rows]
    return "\n".join(lines)


def print_plan(preset: str, out: Path, only: str | None = None, samplers: str | None = None,
               device: str = "auto") -> list[dict]:
    """Plan the study of ``preset`` over the run in ``out`` and print its critical path and scaling table."""
    from motioncomp.runtime.device import resolve_device
    from motioncomp.runtime.errors import MotioncompError
    from motioncomp.study.reproduce import plan_study, select_experiments

    chosen = select_experiments(only)
    if not Path(out).is_dir():
        raise MotioncompError(f"--plan-only reads the stage times of a finished run: {out} is not a directory")
    pipeline = Pipeline(Path(out), progress=False)
    _, results = plan_study(pipeline, preset, str(resolve_device(device)), samplers)
    times = plan_times(pipeline, [results[e] for e in chosen])
    if len(times.missing) == len(times.seconds):
        raise MotioncompError(f"no stage of the {preset} preset has a recorded time in {out}: run it first")
    rows = scaling_table(times)
    print(format_plan(times, {k: pipeline.stages[k].label for k in times.seconds}, rows))
    return rows
