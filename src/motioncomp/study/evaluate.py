"""One experiment's evaluation stage: measure, judge, draw, and write ``result.json``.

An experiment module (``motioncomp.study.experiments.*``) offers four functions, called in
this order on the loaded trajectory sets:

- ``measure(ctx, sets, config) -> dict``: the numbers (JSON-able), stored as the entry's ``data``;
- ``claims(numbers, config) -> list[dict]``: verdicts computed from those numbers only;
- ``report(numbers, config) -> dict``: ``title``, ``text`` and ``tables`` built from the numbers;
- ``figures(ctx, sets, numbers, config) -> list[Path]``: the figure files it draws.

A module that also offers ``pairs(config)`` (sample set -> candidate ground truths) gets the
jerk and duration ratios of those sets in ``numbers["smoothness"]`` before ``claims`` and
``report`` run (:mod:`motioncomp.study.smoothness`; ``config["duration_paths"]`` paths are timed,
all when None).

The entry is the report's input (see :mod:`motioncomp.study.report`).
"""

from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import Sequence

from motioncomp.runtime.files import atomic_write_json
from motioncomp.study.cache import StageContext, source_hash
from motioncomp.study.layout import RESULT_FILE, load_set
from motioncomp.study.smoothness import STORE, smoothness_rows


def evaluation_code(module: ModuleType) -> str:
    """The hash of the code an evaluation of ``module`` runs: it, this module, the study's measures,
    claims, figures, formatting and smoothness, and the metrics and viz packages."""
    from motioncomp import metrics, viz
    from motioncomp.study import claims, evaluate, figures, formatting, measures, smoothness

    return source_hash(module, evaluate, measures, claims, figures, formatting, smoothness, metrics, viz)


def evaluate(ctx: StageContext, module: ModuleType, config: dict, sets: dict[str, str],
             videos: Sequence[str]) -> dict:
    """Run ``module``'s evaluation on the sets of the stages ``sets``; writes ``result.json``, returns the summary."""
    loaded = {name: load_set(ctx, key) for name, key in sets.items()}
    files = [f for v in videos if (f := ctx.summary(v)["file"]) is not None]  # None: a video with nothing to show
    numbers = module.measure(ctx, loaded, config)
    if hasattr(module, "pairs"):
        numbers["smoothness"] = smoothness_rows(loaded, module.pairs(config), config["duration_paths"],
                                                ctx.root / STORE)
    entry = {
        **module.report(numbers, config),
        "figures": [ctx.rel(Path(p)) for p in module.figures(ctx, loaded, numbers, config)],
        "videos": files,
        "claims": module.claims(numbers, config),
        "data": numbers,
    }
    atomic_write_json(ctx.dir / RESULT_FILE, entry)
    return {"result": ctx.rel(ctx.dir / RESULT_FILE)}
