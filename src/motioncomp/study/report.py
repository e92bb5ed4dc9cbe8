"""Render ``results.json`` into ``report.md`` and a self-contained ``report.html``.

The results hold one entry per experiment::

    {"title": str, "text": str,                       # a paragraph of context
     "tables": [{"title", "columns": [...], "rows": [[...]], "note": str}],
     "figures": ["fig.png", ...], "videos": ["clip.mp4", ...],   # relative to the report dir
     "claims": [{"claim": str, "holds": bool | None, "evidence": str}]}

plus top-level ``"meta"`` (preset, seeds, gamma, machine, timings). The renderer knows nothing
about any single experiment, so every number in the report comes from ``results.json``.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

from motioncomp.io import atomic_write_text
from motioncomp.study.formatting import format_cell

MAX_EMBEDDED_VIDEO_BYTES = 4 * 2**20  # per video; larger ones are linked, not embedded


def _verdict(holds) -> str:
    return {True: "reproduced", False: "did not reproduce", None: "inconclusive"}[holds]


def _md_table(table: dict) -> list[str]:
    cols = table["columns"]
    lines = [f"**{table['title']}**", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(format_cell(c) for c in row) + " |" for row in table["rows"]]
    if table.get("note"):
        lines += ["", f"*{table['note']}*"]
    return lines + [""]


def render_markdown(results: dict) -> str:
    """The report as Markdown, figures and videos referenced by relative path."""
    meta = results.get("meta", {})
    out = ["# motioncomp: reproduction of Patil & Gopalan (RSS 2024 workshop)", ""]
    out += [f"- {k}: {format_cell(v)}" for k, v in meta.items() if not isinstance(v, dict)]
    out += ["", "## What reproduced and what didn't", ""]
    for name, exp in results.get("experiments", {}).items():
        for c in exp.get("claims", []):
            out.append(f"- **{name}** — {c['claim']}: **{_verdict(c.get('holds'))}**. {c.get('evidence', '')}")
    for name, exp in results.get("experiments", {}).items():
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


def _embed(path: Path, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode()


def render_html(results: dict, root: Path) -> str:
    """The report as one HTML page with PNG figures (and small videos) embedded as data URIs."""
    esc = html.escape
    meta = results.get("meta", {})
    body = ["<h1>motioncomp: reproduction of Patil &amp; Gopalan (RSS 2024 workshop)</h1><ul>"]
    body += [f"<li>{esc(k)}: {esc(format_cell(v))}</li>" for k, v in meta.items() if not isinstance(v, dict)]
    body += ["</ul><h2>What reproduced and what didn't</h2><ul>"]
    for name, exp in results.get("experiments", {}).items():
        for c in exp.get("claims", []):
            cls = {True: "ok", False: "bad", None: "meh"}[c.get("holds")]
            body.append(
                f"<li><b>{esc(name)}</b> — {esc(c['claim'])}: <span class='{cls}'>{_verdict(c.get('holds'))}</span>."
                f" {esc(c.get('evidence', ''))}</li>"
            )
    body.append("</ul>")
    for name, exp in results.get("experiments", {}).items():
        body.append(f"<h2>{esc(exp.get('title', name))}</h2>")
        if exp.get("text"):
            body.append(f"<p>{esc(exp['text'])}</p>")
        for t in exp.get("tables", []):
            body.append(f"<p><b>{esc(t['title'])}</b></p><table><tr>")
            body += [f"<th>{esc(c)}</th>" for c in t["columns"]]
            body.append("</tr>")
            for row in t["rows"]:
                body.append("<tr>" + "".join(f"<td>{esc(format_cell(c))}</td>" for c in row) + "</tr>")
            body.append("</table>")
            if t.get("note"):
                body.append(f"<p class='note'>{esc(t['note'])}</p>")
        for f in exp.get("figures", []):
            p = root / f
            if p.is_file():
                body.append(f"<figure><img src='{_embed(p, 'image/png')}'><figcaption>{esc(f)}</figcaption></figure>")
        for v in exp.get("videos", []):
            p = root / v
            if p.is_file() and p.stat().st_size <= MAX_EMBEDDED_VIDEO_BYTES:
                body.append(f"<video controls loop muted src='{_embed(p, 'video/mp4')}'></video><p>{esc(v)}</p>")
            elif p.is_file():
                body.append(f"<p><a href='{esc(v)}'>{esc(v)}</a></p>")
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:3px 8px;font-size:90%}"
        "img,video{max-width:100%}.ok{color:#080;font-weight:bold}.bad{color:#b00;font-weight:bold}"
        ".meh{color:#a60;font-weight:bold}.note{font-size:85%;color:#555}"
    )
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>motioncomp report</title>"
        f"<style>{style}</style></head><body>" + "\n".join(body) + "</body></html>\n"
    )


def write_report(results: dict, out_dir: Path) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out_dir`` (atomically); returns both paths."""
    out_dir = Path(out_dir)
    md, page = out_dir / "report.md", out_dir / "report.html"
    atomic_write_text(md, render_markdown(results))
    atomic_write_text(page, render_html(results, out_dir))
    return md, page
