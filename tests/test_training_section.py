"""The report's "Training" section: the trained policies' loss curves as one figure, a table of their last losses,
rendered after the experiments in report.md and report.html (the smoke run's is checked in test_reproduce.py)."""

import json
from types import SimpleNamespace

import pytest

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.report import render_markdown
from motioncomp.study.report_html import render_html
from motioncomp.study.results_check import check_results
from motioncomp.study.training import FIGURE_NAME, TRAINING_KEY, policy_runs, training_section


def write_log(run, records):
    run.mkdir(parents=True)
    (run / "log.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))


@pytest.fixture
def root(tmp_path):
    write_log(tmp_path / "policies" / "reach+x", [{"step": 10, "loss": 0.9}, {"step": 20, "loss": 0.5, "val_loss": 0.6},
                                                   {"step": 30, "loss": 0.3, "val_loss": 0.7}])
    write_log(tmp_path / "policies" / "reach+x_or_reach+y", [{"step": 5, "loss": 1.2}, {"step": 10, "loss": 0.8}])
    (tmp_path / "policies" / "untrained").mkdir()  # no log: not shown
    (tmp_path / "report").mkdir()
    return tmp_path


def test_policy_runs_names_each_trained_policy_by_its_spec(root):
    stages = {"policies/reach+x_or_reach+y": SimpleNamespace(meta={"spec": "reach+x|reach+y"}),
              "policies/reach+x": SimpleNamespace(meta={})}
    keys = ["data/reach+x", "policies/reach+x_or_reach+y", "policies/untrained", "samples/a/ddpm", "policies/reach+x"]
    runs = policy_runs(stages, keys, root)
    assert runs == {"reach+x|reach+y": root / "policies/reach+x_or_reach+y", "reach+x": root / "policies/reach+x"}


def test_section_has_the_figure_and_each_policys_last_losses(root):
    from PIL import Image

    runs = {"reach+x": root / "policies/reach+x", "reach+x|reach+y": root / "policies/reach+x_or_reach+y"}
    section = training_section(runs, root, root / "report" / FIGURE_NAME)
    assert section["figures"] == ["report/training_curves.png"]
    with Image.open(root / "report" / FIGURE_NAME) as im:
        assert im.size == (520, 200)  # two 2.6 x 2.0 in panels side by side at 100 dpi
    rows = section["tables"][0]["rows"]
    assert rows == [["reach+x", 30, 0.3, 0.7, 0.6], ["reach+x|reach+y", 10, 0.8, None, None]]
    assert "2 policies" in section["text"] and "claims" not in section
    assert training_section({}, root, root / "report" / "none.png") is None
    assert not (root / "report" / "none.png").exists()


def test_reports_show_the_section_after_the_experiments(root):
    runs = {"reach+x": root / "policies/reach+x"}
    results = {"meta": {"preset": "smoke"},
               "experiments": {"table1": {"title": "Table I", "tables": [], "figures": [], "claims": []}},
               TRAINING_KEY: training_section(runs, root, root / "report" / FIGURE_NAME)}
    md = render_markdown(check_results(results, root / "results.json"))
    assert md.index("## Run settings") < md.index("## Table I") < md.index("## Training")  # md: settings come first
    assert "![training_curves](report/training_curves.png)" in md and "| reach+x | 30 | 0.3 | 0.7 | 0.6 |" in md
    page = render_html(results, root)
    assert page.index("id='exp-table1'") < page.index("id='exp-training'") < page.index("id='settings'")
    assert page.count("data:image/png;base64,") == 1
    bad = dict(results, training={"title": "Training", "figures": "report/training_curves.png"})
    with pytest.raises(MotioncompError, match="training.figures must be a list of strings"):
        check_results(bad, root / "results.json")
