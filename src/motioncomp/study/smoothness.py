"""Smoothness of the study's sampled sets against their ground truths: the jerk and duration ratio columns.

An experiment module that offers ``pairs(config) -> {sample set: [candidate ground truths]}``
gets, in its numbers, a ``smoothness`` entry per sample set (see
:func:`motioncomp.study.evaluate.evaluate`): :func:`~motioncomp.metrics.smoothness_summary` of
the samples against their reference, where the reference is the candidate nearest the samples by
MMD-FK (for blends that may land in either of two modes). Tables read it with :func:`ratio_cells`.

Durations are timed on the first ``duration_paths`` trajectories of each set (all when None) and
remembered by the set's content: for the rest of the process, and, given a ``store`` (the study's
:data:`STORE` under its run directory), in a file that any later process reads, keyed on the content
and the code that times it. A ground truth serves several sample sets, and the executability
experiment measures the same sets as the experiments' own tables, in another process when the stages
run side by side.
"""

from __future__ import annotations

import hashlib
import io
from collections import OrderedDict
from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.metrics import DEFAULT_GAMMA, mmd_fk, smoothness_summary
from motioncomp.metrics.smoothness import time_optimal_durations
from motioncomp.trajectories import TrajectorySet

COLUMNS = ["jerk ratio", "duration ratio"]
NOTE = ("Jerk ratio: mean |Δ³q| of the samples over the ground truth's at the same initial states; duration ratio: "
        "median time-optimal duration under the FR3's velocity and acceleration limits (toppra) over the ground "
        "truth's, {paths} of each.")
_MEMO: OrderedDict[tuple, np.ndarray] = OrderedDict()
_MEMO_SIZE = 256  # sets; a few hundred floats each
STORE = ".cache/durations"  # under a study's run directory: durations of sets, one .npy file each
TIMING_CODE = ("motioncomp.metrics.smoothness", "motioncomp.robot")  # what decides a duration


def note(config: dict) -> str:
    """The table note explaining the ratio columns."""
    paths = config.get("duration_paths")
    return NOTE.format(paths="all trajectories" if paths is None else f"the first {paths} trajectories")


def set_durations(ts: TrajectorySet, paths: int | None, store: Path | None = None) -> np.ndarray:
    """Time-optimal durations of the first ``paths`` trajectories of ``ts`` (all when None), memoised by content
    (and kept in the directory ``store`` when given)."""
    q = np.ascontiguousarray(ts.q[:paths], dtype=np.float64)
    key = (hashlib.sha1(q.tobytes()).hexdigest(), q.shape)
    if key not in _MEMO:
        _MEMO[key] = _timed(q, key[0], store)
        while len(_MEMO) > _MEMO_SIZE:
            _MEMO.popitem(last=False)
    return _MEMO[key]


def _timed(q: np.ndarray, digest: str, store: Path | None) -> np.ndarray:
    if store is None:
        return time_optimal_durations(q)
    from motioncomp.runtime.files import atomic_write_bytes
    from motioncomp.study.codehash import code_hash

    path = Path(store) / f"{digest}-{q.shape[0]}-{code_hash(*TIMING_CODE)}.npy"
    try:
        d = np.load(path)
        if d.shape == (q.shape[0],):
            return d
    except (OSError, ValueError):
        pass
    d = time_optimal_durations(q)
    buf = io.BytesIO()
    np.save(buf, d)
    atomic_write_bytes(path, buf.getvalue())
    return d


def nearest(samples: TrajectorySet, candidates: dict[str, TrajectorySet], gamma: float = DEFAULT_GAMMA) -> str:
    """The name of the candidate set nearest ``samples`` by MMD-FK (the only one when there is one)."""
    if len(candidates) == 1:
        return next(iter(candidates))
    return min(candidates, key=lambda name: mmd_fk(samples.q, candidates[name].q, gamma))


def compact(summary: dict) -> dict:
    """The numbers a table shows from a :func:`~motioncomp.metrics.smoothness_summary`."""
    s, r = summary["samples"], summary["reference"]
    return {"jerk_ratio": summary["jerk_ratio"], "duration_ratio": summary["duration_ratio"],
            "jerk": s["jerk_mean"], "reference_jerk": r["jerk_mean"],
            "duration_s": s["duration_median"], "reference_duration_s": r["duration_median"],
            "outside_limits": s["limits"]["outside"], "worst_limit_rad": s["limits"]["worst_rad"],
            "endpoint": s["endpoint"]}


def smoothness_rows(sets: dict[str, TrajectorySet], pairs: dict[str, Sequence[str]],
                    paths: int | None, store: Path | None = None) -> dict[str, dict]:
    """For each sample set in ``pairs``: its reference (nearest candidate) and :func:`compact` numbers,
    durations timed on the first ``paths`` trajectories of both sets (all when None; kept in ``store``,
    see :func:`set_durations`). Samples are judged
    by the reference's spec, so those compared with a pure reach get its end-point error (off-axis
    displacement)."""
    out = {}
    for name, refs in pairs.items():
        ref = nearest(sets[name], {r: sets[r] for r in refs})
        durations = (set_durations(sets[name], paths, store), set_durations(sets[ref], paths, store))
        summary = smoothness_summary(sets[name], sets[ref], max_duration_paths=paths,
                                     spec=sets[ref].meta.get("spec"), durations=durations)
        out[name] = {"reference": ref, **compact(summary)}
    return out


def ratio_cells(numbers: dict, name: str) -> list:
    """The jerk-ratio and duration-ratio cells of sample set ``name`` (None where not measured)."""
    row = numbers.get("smoothness", {}).get(name)
    return [None, None] if row is None else [row["jerk_ratio"], row["duration_ratio"]]
