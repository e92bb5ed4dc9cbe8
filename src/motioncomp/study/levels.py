"""Fewer levels: do the study's tables keep their numbers when every composition runs fewer reverse levels?

:func:`run_at_levels` copies a finished ``motioncomp reproduce`` run (its datasets, policies and ground
truths are reused) and reruns the chosen experiments with every composition's reverse chain at K levels
(``reproduce --levels K``, the samplers' own seeds). :func:`compare_results` then reads each experiment's
``result.json`` from both runs and checks every value with a 95% interval the experiment holds (MMD-FK cells,
rates, reductions, wherever they sit in the numbers) against the base run's: the K-level value must lie inside
the base value's interval, on every row. Claims whose verdict changed are listed beside.

``python -m motioncomp.study.levels RUN --levels 10,15,20 --only table1,table2,fig4,fig5 --out DIR`` prints
the table as markdown (docs/presets.md, "Levels").
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path
from typing import Iterator, Sequence

from motioncomp.runtime.files import read_json
from motioncomp.study.cache import LOG_FILE
from motioncomp.study.layout import RESULT_FILE, RESULTS_FILE

INTERVAL = ("value", "low", "high")
TABLES = ("table1", "table2", "fig4", "fig5")
PART_FIELDS = {"fewshot": "fewshot_steps", "obstacles": "obstacle_steps"}  # experiments off the tables' levels


def interval_cells(numbers, path: str = "") -> Iterator[tuple[str, dict]]:
    """Every value with a bootstrap interval (a dict with ``value``, ``low`` and ``high``) in an experiment's
    numbers, with its path of keys and indices."""
    if isinstance(numbers, dict):
        if all(k in numbers for k in INTERVAL):
            yield path, numbers
            return
        for k, v in numbers.items():
            yield from interval_cells(v, f"{path}/{k}")
    elif isinstance(numbers, list):
        for i, v in enumerate(numbers):
            yield from interval_cells(v, f"{path}[{i}]")


def _result(run: Path, exp: str) -> dict:
    return read_json(run / "results" / exp / RESULT_FILE)


def compare_results(base: Path, other: Path, experiments: Sequence[str] = TABLES) -> dict[str, dict]:
    """Per experiment: how many of its interval values ``other`` holds inside the base run's intervals, the ones
    outside (path, value, base interval) and the claims whose verdict differs (id, base, other)."""
    out = {}
    for exp in experiments:
        a, b = _result(base, exp), _result(other, exp)
        ref = dict(interval_cells(a["data"]))
        cells = [(p, c["value"], ref[p]) for p, c in interval_cells(b["data"]) if p in ref]
        outside = [(p, v, (r["low"], r["high"])) for p, v, r in cells
                   if v is not None and r["low"] is not None and not r["low"] <= v <= r["high"]]
        verdicts = {c["claim"]: c["holds"] for c in a["claims"]}
        changed = [(c["claim"], verdicts[c["claim"]], c["holds"]) for c in b["claims"]
                   if c["claim"] in verdicts and verdicts[c["claim"]] != c["holds"]]
        out[exp] = {"cells": len(cells), "inside": len(cells) - len(outside), "outside": outside,
                    "claims": len(verdicts), "claims_changed": changed}
    return out


def run_at_levels(base: Path, out: Path, levels: int, only: Sequence[str] = TABLES) -> dict:
    """Copy the run ``base`` to ``out`` (unless there already) and rerun the experiments ``only`` with every
    composition at ``levels`` levels; the stage seconds of its compositions and its wall time."""
    from motioncomp.study.reproduce import reproduce

    if not out.exists():
        shutil.copytree(base, out, symlinks=True)
    t0 = time.perf_counter()
    res = reproduce(preset="quick", out=out, only=",".join(only), progress=False, levels=levels,
                    log=lambda *a, **k: None)
    rerun = {k for k, status in res["stages"].items() if status == "ran"}
    records = [json.loads(line) for line in (out / LOG_FILE).read_text().splitlines()]
    ran = {r["stage"]: r["seconds"] for r in records if r["status"] == "ran" and r["stage"] in rerun}  # the last
    return {"levels": levels, "wall_s": time.perf_counter() - t0, "stages_s": sum(ran.values()),
            "sampling_s": sum(s for k, s in ran.items() if k.startswith("samples/"))}


def base_levels(run: Path, exp: str) -> int | None:
    """The levels the run ``run`` used for experiment ``exp`` (its preset's field for that part of the study)."""
    cfg = read_json(run / RESULTS_FILE)["meta"]["preset_config"]
    own = cfg.get(PART_FIELDS.get(exp, ""))
    return cfg["sampling_steps"] if own is None else own


def markdown(rows: dict[int, dict], timings: dict[int, dict], base: dict[str, int | None]) -> str:
    """The per-table comparison as a markdown table: a row per experiment and K (``base``: the base run's levels
    per experiment)."""
    lines = ["| table | base levels | levels | values inside the base interval | claims changed | stages s (sampling) |",
             "|---|---|---|---|---|---|"]
    for k in sorted(rows):
        t = timings[k]
        for exp, r in rows[k].items():
            changed = "; ".join(f"{c[0][:60]}: {c[1]} -> {c[2]}" for c in r["claims_changed"]) or "none"
            lines.append(f"| {exp} | {base[exp]} | {k} | {r['inside']} / {r['cells']} | {changed} "
                         f"| {t.get('stages_s', 0):.1f} ({t['sampling_s']:.1f}) |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m motioncomp.study.levels RUN --levels 10,15,20 --out DIR``: the comparison as markdown."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--levels", default="10,15,20")
    ap.add_argument("--only", default=",".join(TABLES))
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    only = [e for e in a.only.split(",") if e]
    base = {exp: base_levels(a.run, exp) for exp in only}
    rows, timings = {}, {}
    for k in (int(x) for x in a.levels.split(",")):
        timings[k] = run_at_levels(a.run, a.out / f"levels{k}", k, only)
        rows[k] = compare_results(a.run, a.out / f"levels{k}", only)
        (a.out / "levels.json").write_text(json.dumps({"rows": rows, "timings": timings}, indent=1))
        print(markdown({k: rows[k]}, timings, base), flush=True)
    print(markdown(rows, timings, base))


if __name__ == "__main__":
    main()
