"""Render ``results.json`` into ``report.md`` and a self-contained ``report.html``.

The results hold one entry per experiment::

    {"title": str, "text": str,                       # a paragraph of context
     "tables": [{"title", "columns": [...], "rows": [[...]], "note": str}],
     "figures": ["fig.png", ...], "videos": ["clip.mp4", ...],   # relative to the report dir
     "claims": [{"claim", "holds": bool | None, "evidence", "short", "paper", "ours", "timed"?}]}

plus top-level ``"meta"`` (preset, seeds, gamma, machine, timings) and, where the study trained policies,
``"training"``: an entry of the same shape without claims (each policy's loss curves,
:mod:`motioncomp.study.training`), shown after the experiments. The renderer knows nothing
about any single experiment: the scoreboard that opens the report has one row per claim of
every experiment in the results, in their order, so a new experiment's claims appear in it
without any change here (see :mod:`motioncomp.study.claims` for the claim fields; older
results without ``short``/``paper``/``ours`` still render). Every number comes from
``results.json``; :func:`render_report` re-renders a run's report from it without running stages.
"""

from __future__ import annotations

from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_text, read_json
from motioncomp.study.formatting import format_cell
from motioncomp.study.scoreboard import (SCOREBOARD_COLUMNS, SCOREBOARD_HEADING, TITLE, VERDICTS, paper_beside,
                                         scoreboard, sections, verdict_counts)


def _md_cell(v) -> str:
    return format_cell(v).replace("|", "\\|").replace("\n", " ")


def _md_table(table: dict) -> list[str]:
    order = paper_beside(table["columns"])
    cols = [table["columns"][i] for i in order]
    lines = [f"**{table['title']}**", "", "| " + " | ".join(map(_md_cell, cols)) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_md_cell(row[i]) for i in order) + " |" for row in table["rows"]]
    if table.get("note"):
        lines += ["", f"*{table['note']}*"]
    return lines + [""]


def _md_scoreboard(rows: list[dict]) -> list[str]:
    n = verdict_counts(rows)
    counts = ", ".join(f"{badge} {n[v]} {v}" for v, _, badge in VERDICTS.values())
    out = [f"## {SCOREBOARD_HEADING}", "", f"**{len(rows)} claims:** {counts}.", ""]
    out += ["| " + " | ".join(SCOREBOARD_COLUMNS) + " |", "|" + "---|" * len(SCOREBOARD_COLUMNS)]
    out += [f"| {r['experiment']} | {_md_cell(r['short'])} | {_md_cell(r['paper'])} | {_md_cell(r['ours'])} | "
            f"{r['badge']} {r['verdict']} |" for r in rows]
    out += ["", "<details><summary>Evidence for each claim</summary>", ""]
    out += [f"- **{r['experiment']}** — {r['claim']}: **{r['verdict']}**. {r['evidence']}" for r in rows]
    return out + ["", "</details>"]


def render_markdown(results: dict) -> str:
    """The report as Markdown: the scoreboard, then each experiment; figures and videos by relative path."""
    meta = results.get("meta", {})
    out = [f"# {TITLE}", "", *_md_scoreboard(scoreboard(results)), "", "## Run settings", ""]
    out += [f"- {k}: {format_cell(v)}" for k, v in meta.items() if not isinstance(v, dict)]
    for name, exp in sections(results):
        out += ["", f"## {exp.get('title', name)}", ""]
        if exp.get("text"):
            out += [exp["text"], ""]
        for t in exp.get("tables", []):
            out += _md_table(t)
        out += [f"![{Path(f).stem}]({f})" for f in exp.get("figures", [])]
        out += [f"- video: [{Path(v).name}]({v})" for v in exp.get("videos", [])]
    if isinstance(meta.get("timings"), dict):
        out += ["", "## Timings", "", "| stage | seconds |", "|---|---|"]
        out += [f"| {k} | {v:.1f} |" for k, v in meta["timings"].items()]
    return "\n".join(out) + "\n"


def write_report(results: dict, out_dir: Path) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out_dir`` (atomically); returns both paths."""
    from motioncomp.study.report_html import render_html

    out_dir = Path(out_dir)
    md, page = out_dir / "report.md", out_dir / "report.html"
    atomic_write_text(md, render_markdown(results))
    atomic_write_text(page, render_html(results, out_dir))
    return md, page


def render_report(out_dir: Path) -> tuple[Path, Path]:
    """Re-render ``report.md`` and ``report.html`` of a finished run from its ``results.json`` (no stage runs)."""
    from motioncomp.study.layout import RESULTS_FILE

    path = Path(out_dir) / RESULTS_FILE
    if not path.is_file():
        raise MotioncompError(f"no {RESULTS_FILE} in {out_dir} (run `motioncomp reproduce` there first)")
    from motioncomp.study.results_check import check_results

    return write_report(check_results(read_json(path), path), Path(out_dir))
