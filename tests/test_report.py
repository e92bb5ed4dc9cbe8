"""The report's renderer on hand-made results: the scoreboard comes first, one row per claim of every experiment."""

import json
import re

import numpy as np
import pytest

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.claims import claim, fraction_interval
from motioncomp.study.formatting import ours_cell
from motioncomp.study.report import render_markdown, render_report
from motioncomp.study.report_html import render_html
from motioncomp.study.scoreboard import paper_beside, scoreboard, verdict_counts


def make_results() -> dict:
    """Three experiments, one of them unknown to the renderer, claims old-style and new-style."""
    mmd = {"value": 0.4589, "low": 0.3166, "high": 0.6881, "protocol": "paired"}
    return {
        "meta": {"preset": "smoke", "samplers": "ddpm, ula", "total_s": 12.0, "timings": {"toy2d": 1.5}},
        "experiments": {
            "table1": {"title": "Table I: composition", "text": "context",
                       "tables": [{"title": "Composed A·B", "columns": ["mode", "MMD-FK to A", "MMD-FK to +X",
                                                                        "paper A", "paper +X"],
                                   "rows": [["product", mmd, 0.5, 0.055, 0.0578]], "note": "paired"}],
                       "figures": [], "videos": [],
                       "claims": [claim("A·B (product, ddpm) samples sit in the shared mode +X", False, "12% along +x",
                                        short="A·B product samples +X", paper="MMD-FK to +X 0.0578", ours=mmd),
                                  claim("ULA < ddpm", None, "intervals overlap", paper=0.0518, ours="0.43 vs 0.46")]},
            "fig4": {"title": "Fig. 4", "claims": [
                {"claim": "old-style claim on reach+x|reach+y", "holds": True, "evidence": "88% nearer reach+y"}]},
            "fewshot": {"title": "Few-shot composition", "claims": [
                claim("composing from 10 demos works", True, "MMD below the bar", short="10 demos suffice",
                      ours=fraction_interval(0.9, 10))]},
        },
    }


def test_scoreboard_has_every_claim_in_order():
    rows = scoreboard(make_results())
    assert [r["experiment"] for r in rows] == ["table1", "table1", "fig4", "fewshot"]
    assert [r["verdict"] for r in rows] == ["did not reproduce", "inconclusive", "reproduced", "reproduced"]
    assert rows[0]["short"] == "A·B product samples +X" and rows[0]["ours"] == "0.459 [0.317, 0.688]"
    assert rows[1]["paper"] == "0.0518" and rows[2]["short"] == "old-style claim on reach+x|reach+y"
    assert rows[2]["paper"] == "–" and rows[2]["ours"] == "–"  # old results without the new fields still render
    assert verdict_counts(rows) == {"reproduced": 2, "did not reproduce": 1, "inconclusive": 1}


def test_fraction_interval_is_wilson():
    lo_hi = fraction_interval(0.0, 8)
    z2 = 1.959964**2
    assert lo_hi["low"] == 0.0 and lo_hi["high"] == pytest.approx(z2 / (8 + z2), abs=1e-4)  # Wilson's upper bound at k=0
    mid = fraction_interval(0.5, 100)
    assert mid["low"] < 0.5 < mid["high"] and mid["high"] - mid["low"] == pytest.approx(0.19, abs=0.01)
    assert ours_cell(fraction_interval(0.875, 8)) == "88% [53–98%] of 8"


def test_paper_columns_move_beside_ours():
    cols = ["mode", "MMD-FK to A", "MMD-FK to +X", "fraction", "paper A", "paper +X", "paper"]
    order = paper_beside(cols)
    assert [cols[i] for i in order] == ["mode", "MMD-FK to A", "paper A", "MMD-FK to +X", "paper +X", "fraction",
                                        "paper"]
    assert sorted(order) == list(range(len(cols)))


def test_markdown_opens_with_the_scoreboard():
    md = render_markdown(make_results())
    head, rest = md.split("## Run settings", 1)
    assert "## What reproduced and what didn't" in head and "**4 claims:**" in head
    rows = [line for line in head.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert len(rows) == 4 and "fewshot" in rows[3] and "🟢 reproduced" in rows[3]
    # Every row has 5 cells: the '|' in a spec is escaped.
    assert all(len(re.split(r"(?<!\\)\|", r)) == 7 for r in rows)
    assert "<details>" in head and "88% nearer reach+y" in head
    assert rest.index("Table I") < rest.index("Few-shot composition")
    # The paper's value sits beside ours in the experiment's table.
    assert "| mode | MMD-FK to A | paper A | MMD-FK to +X | paper +X |" in rest


def test_html_is_self_contained_and_leads_with_the_scoreboard(tmp_path):
    page = render_html(make_results(), tmp_path)
    body = page.split("<body>", 1)[1]
    assert body.index("id='scoreboard'") < body.index("id='exp-table1'") < body.index("id='exp-fewshot'")
    board = body[body.index("id='scoreboard'"): body.index("</section>")]
    assert board.count("<tr") == 5 and board.count("<details>") == 4  # header + one row per claim
    assert board.count("badge bad'>did not reproduce") == 1 and board.count("badge ok'>reproduced") == 2
    assert "href='#exp-fewshot'" in board and "12% along +x" in board
    assert not re.search(r"(src|href)=['\"]?(https?:)?//", page) and "<link" not in page and "<script" not in page
    assert "<th class='paper'>paper A</th>" in page


def test_render_report_rerenders_from_results_json(tmp_path):
    with pytest.raises(MotioncompError, match="no results.json"):
        render_report(tmp_path)
    (tmp_path / "results.json").write_text(json.dumps(make_results()))
    md, page = render_report(tmp_path)
    assert md.read_text().startswith("# motioncomp") and "id='scoreboard'" in page.read_text()


def test_report_only_cli(tmp_path, capsys):
    from motioncomp.cli.main import main

    (tmp_path / "results.json").write_text(json.dumps(make_results()))
    main(["reproduce", "--report-only", "--out", str(tmp_path)])
    assert (tmp_path / "report.html").is_file() and "report:" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        main(["reproduce", "--report-only", "--out", str(tmp_path / "missing")])
    assert e.value.code == 2


def test_claims_keep_their_old_fields():
    c = claim("x", np.bool_(True), "e")
    assert c == {"claim": "x", "holds": True, "evidence": "e", "short": "x", "paper": None, "ours": None}
    assert type(c["holds"]) is bool
