"""What ``reproduce --report-only`` checks about a ``results.json`` before rendering it.

The renderers (:mod:`motioncomp.study.report`, :mod:`motioncomp.study.report_html`) trust the
layout :mod:`motioncomp.study.report` documents; a hand-edited or foreign file that breaks it
gets a one-line error naming the field, not a traceback halfway through the render.
"""

from __future__ import annotations

from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.scoreboard import TRAINING_KEY


def _need(ok: bool, where: Path, field: str, expected: str, got) -> None:
    if not ok:
        raise MotioncompError(f"{where}: {field} must be {expected}, got {type(got).__name__} {got!r:.60}")


def _strings(value, where: Path, field: str) -> None:
    _need(isinstance(value, list) and all(isinstance(v, str) for v in value), where, field, "a list of strings", value)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_interval(v, where: Path, field: str) -> None:
    """An 'ours' cell that looks like an interval must hold numbers or nulls (the renderers format them)."""
    if isinstance(v, dict) and {"value", "low", "high"} <= v.keys():
        _need(all(_number(v[k]) or v[k] is None for k in ("value", "low", "high")), where, field,
              "an interval of numbers", v)


def _check_experiment(name: str, exp, where: Path) -> None:
    field = name if name == TRAINING_KEY else f"experiments.{name}"
    _need(isinstance(exp, dict), where, field, "an object", exp)
    for key in ("title", "text"):
        _need(isinstance(exp.get(key, ""), str), where, f"{field}.{key}", "a string", exp.get(key))
    for key in ("figures", "videos"):
        _strings(exp.get(key, []), where, f"{field}.{key}")
    tables = exp.get("tables", [])
    _need(isinstance(tables, list), where, f"{field}.tables", "a list", tables)
    for i, t in enumerate(tables):
        _need(isinstance(t, dict), where, f"{field}.tables[{i}]", "an object", t)
        _strings(t.get("columns", []), where, f"{field}.tables[{i}].columns")
        rows = t.get("rows", [])
        _need(isinstance(rows, list) and all(isinstance(r, list) for r in rows), where,
              f"{field}.tables[{i}].rows", "a list of lists", rows)
    claims = exp.get("claims", [])
    _need(isinstance(claims, list), where, f"{field}.claims", "a list", claims)
    for i, c in enumerate(claims):
        _need(isinstance(c, dict) and isinstance(c.get("claim"), str), where, f"{field}.claims[{i}]",
              "an object with a 'claim' string", c)
        _need(c.get("holds") in (True, False, None), where, f"{field}.claims[{i}].holds", "true, false or null",
              c.get("holds"))
        _check_interval(c.get("ours"), where, f"{field}.claims[{i}].ours")


def check_results(doc, where: Path) -> dict:
    """``doc`` if it has the layout of a ``results.json``; a one-line error naming the first bad field."""
    _need(isinstance(doc, dict), where, "the results", "a JSON object", doc)
    meta = doc.get("meta", {})
    _need(isinstance(meta, dict), where, "meta", "an object", meta)
    timings = meta.get("timings", {})
    if isinstance(timings, dict):
        _need(all(_number(v) for v in timings.values()), where, "meta.timings", "an object of numbers", timings)
    experiments = doc.get("experiments", {})
    _need(isinstance(experiments, dict), where, "experiments", "an object", experiments)
    for name, exp in experiments.items():
        _check_experiment(name, exp, where)
    if TRAINING_KEY in doc:  # the trained policies' curves, in an experiment's shape
        _check_experiment(TRAINING_KEY, doc[TRAINING_KEY], where)
    return doc
