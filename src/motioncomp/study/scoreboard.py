"""The scoreboard that opens the report: one row per claim of every experiment, with its verdict.

Shared by the Markdown and HTML renderers (:mod:`motioncomp.study.report`,
:mod:`motioncomp.study.report_html`), with the order of the sections that follow it (:func:`sections`).
"""

from __future__ import annotations

from motioncomp.study.formatting import format_cell, ours_cell

TITLE = "motioncomp: reproduction of Patil & Gopalan (RSS 2024 workshop)"
SCOREBOARD_HEADING = "What reproduced and what didn't"
# holds -> (verdict, css class, markdown badge)
VERDICTS = {True: ("reproduced", "ok", "🟢"), False: ("did not reproduce", "bad", "🔴"),
            None: ("inconclusive", "meh", "🟡")}
SCOREBOARD_COLUMNS = ("experiment", "claim", "paper", "ours (95% interval)", "verdict")

TRAINING_KEY = "training"  # the results' section of the trained policies' curves


def sections(results: dict) -> list[tuple[str, dict]]:
    """The report's sections after the scoreboard, in order: every experiment, then the training section if any."""
    out = list(results.get("experiments", {}).items())
    return out + ([(TRAINING_KEY, results[TRAINING_KEY])] if TRAINING_KEY in results else [])


def scoreboard(results: dict) -> list[dict]:
    """One row per claim of every experiment, in order: experiment key and title, the claim in a few words
    (``short``), the paper's number (``paper``, '–' if none), ours (``ours``), the verdict, full text, evidence."""
    rows = []
    for name, exp in results.get("experiments", {}).items():
        for c in exp.get("claims", []):
            verdict, css, badge = VERDICTS[c.get("holds")]
            rows.append({"experiment": name, "title": exp.get("title", name), "short": c.get("short") or c["claim"],
                         "paper": format_cell(c.get("paper")), "ours": ours_cell(c.get("ours")),
                         "verdict": verdict, "css": css, "badge": badge, "claim": c["claim"],
                         "evidence": c.get("evidence", "")})
    return rows


def verdict_counts(rows: list[dict]) -> dict[str, int]:
    """How many scoreboard rows have each verdict (every verdict present, zeros included)."""
    return {v: sum(r["verdict"] == v for r in rows) for v, _, _ in VERDICTS.values()}


def paper_beside(columns: list[str]) -> list[int]:
    """Column order with each ``paper X`` column moved right after the last column ending in ``X``.

    Tables list the paper's values at the end (``MMD-FK to A`` ... ``paper A``); the report shows
    each next to ours. Columns without a match keep their place.
    """
    order = [i for i, c in enumerate(columns) if not c.startswith("paper ")]
    for i, c in enumerate(columns):
        if not c.startswith("paper "):
            continue
        suffix = c[len("paper "):]
        matches = [k for k, j in enumerate(order) if columns[j].endswith(suffix) and not columns[j].startswith("paper")]
        order.insert(matches[-1] + 1 if matches else len(order), i)
    return order
