"""``report.html``: one self-contained page (inline CSS, figures and small videos as data URIs, no network).

Layout: the scoreboard first (one row per claim with a coloured verdict badge; the full claim
and its evidence fold out under the row), then each experiment's text and tables (the paper's
columns beside ours, tinted), figures and videos, the trained policies' loss curves ("training"), then the
run's settings and timings.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

from motioncomp.study.formatting import format_cell
from motioncomp.study.scoreboard import (SCOREBOARD_COLUMNS, SCOREBOARD_HEADING, TITLE, VERDICTS, paper_beside,
                                         scoreboard, sections, verdict_counts)

MAX_EMBEDDED_VIDEO_BYTES = 4 * 2**20  # per video; larger ones are linked, not embedded
SCOREBOARD_ID = "scoreboard"
COLUMN_WIDTHS = (7, 33, 17, 31, 12)  # percent, in the order of SCOREBOARD_COLUMNS

STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;max-width:1240px;margin:0 auto;
 padding:14px 20px;line-height:1.35;color:#1f2328;background:#fff}
h1{font-size:22px;margin:4px 0 2px}h2{font-size:19px;margin:26px 0 6px;border-bottom:1px solid #d0d7de}
h3{font-size:15px;margin:14px 0 4px}.sub{color:#57606a;font-size:13px;margin:0 0 8px}
.counts{margin:4px 0 8px;font-size:14px}.counts .badge{margin-right:4px}
table{border-collapse:collapse;margin:4px 0 10px;font-size:13px}td,th{border:1px solid #d0d7de;padding:3px 7px;
 vertical-align:top;text-align:left}th{background:#f6f8fa}
table.score{width:100%;font-size:13px}table.score td{padding:2px 7px}table.score tr:nth-child(even){background:#f9fafb}
table.score td.exp{white-space:nowrap}table.score tr.first td{border-top:2px solid #8c959f}
table.score td.exp a{color:#0969da;text-decoration:none}
table.score td.num{font-variant-numeric:tabular-nums;color:#24292f}
details summary{cursor:pointer}details[open] summary{font-weight:600}details p{margin:3px 0 4px;color:#424a53}
.badge{display:inline-block;padding:1px 8px;border-radius:10px;color:#fff;font-weight:600;font-size:12px;
 white-space:nowrap}.ok{background:#1a7f37}.bad{background:#cf222e}.meh{background:#bf8700}
th.paper,td.paper{background:#f1ecff}.scroll{overflow-x:auto}.note{font-size:12px;color:#57606a;margin-top:-4px}
.media{display:flex;flex-wrap:wrap;gap:12px}figure{margin:0;max-width:100%}figure img,figure video{max-width:100%;
 border:1px solid #d0d7de}figcaption{font-size:12px;color:#57606a}
"""


def _embed(path: Path, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode()


def _badge(css: str, text: str) -> str:
    return f"<span class='badge {css}'>{html.escape(text)}</span>"


def _scoreboard(results: dict) -> list[str]:
    esc, rows = html.escape, scoreboard(results)
    n = verdict_counts(rows)
    counts = " ".join(_badge(css, f"{n[v]} {v}") for v, css, _ in VERDICTS.values())
    out = [f"<section id='{SCOREBOARD_ID}'><h2>{esc(SCOREBOARD_HEADING)}</h2>",
           f"<p class='counts'><b>{len(rows)} claims</b> &nbsp;{counts} &nbsp;<span class='sub'>click a claim for "
           "its full statement and evidence</span></p>",
           "<table class='score'><colgroup>" + "".join(f"<col style='width:{w}%'>" for w in COLUMN_WIDTHS)
           + "</colgroup><tr>" + "".join(f"<th>{esc(c)}</th>" for c in SCOREBOARD_COLUMNS) + "</tr>"]
    for i, r in enumerate(rows):
        first = i == 0 or rows[i - 1]["experiment"] != r["experiment"]
        out.append(
            f"<tr{' class=first' if first else ''}><td class='exp'>"
            f"<a href='#exp-{esc(r['experiment'])}' title='{esc(r['title'])}'>"
            f"{esc(r['experiment'])}</a></td><td><details><summary>{esc(r['short'])}</summary>"
            f"<p>{esc(r['claim'])}</p><p>{esc(r['evidence'])}</p></details></td>"
            f"<td class='num'>{esc(r['paper'])}</td><td class='num'>{esc(r['ours'])}</td>"
            f"<td>{_badge(r['css'], r['verdict'])}</td></tr>")
    return out + ["</table></section>"]


def _table(t: dict) -> list[str]:
    esc, order = html.escape, paper_beside(t["columns"])
    cls = ["paper" if t["columns"][i].startswith("paper") else "" for i in order]
    out = [f"<h3>{esc(t['title'])}</h3><div class='scroll'><table><tr>"]
    out += [f"<th class='{c}'>{esc(t['columns'][i])}</th>" for i, c in zip(order, cls)]
    out.append("</tr>")
    for row in t["rows"]:
        out.append("<tr>" + "".join(f"<td class='{c}'>{esc(format_cell(row[i]))}</td>" for i, c in zip(order, cls))
                   + "</tr>")
    out.append("</table></div>")
    if t.get("note"):
        out.append(f"<p class='note'>{esc(t['note'])}</p>")
    return out


def _media(exp: dict, root: Path) -> list[str]:
    esc, out = html.escape, []
    for f in exp.get("figures", []):
        p = root / f
        if p.is_file():
            out.append(f"<figure><img alt='{esc(Path(f).stem)}' src='{_embed(p, 'image/png')}'>"
                       f"<figcaption>{esc(f)}</figcaption></figure>")
    for v in exp.get("videos", []):
        p = root / v
        if p.is_file() and p.stat().st_size <= MAX_EMBEDDED_VIDEO_BYTES:
            out.append(f"<figure><video controls loop muted playsinline src='{_embed(p, 'video/mp4')}'></video>"
                       f"<figcaption>video: {esc(v)}</figcaption></figure>")
        elif p.is_file():
            out.append(f"<figure><figcaption><a href='{esc(v)}'>video: {esc(v)}</a></figcaption></figure>")
    return ["<div class='media'>", *out, "</div>"] if out else []


def _experiment(name: str, exp: dict, root: Path) -> list[str]:
    esc = html.escape
    out = [f"<section id='exp-{esc(name)}'><h2>{esc(exp.get('title', name))}</h2>"]
    if exp.get("text"):
        out.append(f"<p>{esc(exp['text'])}</p>")
    for t in exp.get("tables", []):
        out += _table(t)
    return out + _media(exp, root) + ["</section>"]


def _settings(meta: dict) -> list[str]:
    esc = html.escape
    out = ["<section id='settings'><h2>Run settings</h2><details><summary>preset, seeds, protocol, machine</summary>"
           "<ul>"]
    out += [f"<li>{esc(k)}: {esc(format_cell(v))}</li>" for k, v in meta.items() if not isinstance(v, dict)]
    out.append("</ul></details>")
    if isinstance(meta.get("timings"), dict):
        out.append("<h3>Timings</h3><table><tr><th>stage</th><th>seconds</th></tr>")
        out += [f"<tr><td>{esc(k)}</td><td>{v:.1f}</td></tr>" for k, v in meta["timings"].items()]
        out.append("</table>")
    return out + ["</section>"]


def _subtitle(meta: dict) -> str:
    parts = [f"preset {meta['preset']}" if "preset" in meta else None,
             f"samplers {meta['samplers']}" if "samplers" in meta else None,
             f"{meta['total_s']:.0f} s of compute" if isinstance(meta.get("total_s"), (int, float)) else None,
             str(meta["machine"]) if "machine" in meta else None]
    return " · ".join(html.escape(p) for p in parts if p)


def render_html(results: dict, root: Path) -> str:
    """The report as one HTML page with PNG figures (and small videos) embedded as data URIs."""
    meta = results.get("meta", {})
    body = [f"<header><h1>{html.escape(TITLE)}</h1><p class='sub'>{_subtitle(meta)}</p></header>",
            *_scoreboard(results)]
    for name, exp in sections(results):
        body += _experiment(name, exp, Path(root))
    body += _settings(meta)
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'><title>motioncomp report</title>"
            f"<style>{STYLE}</style></head><body>" + "\n".join(body) + "</body></html>\n")
