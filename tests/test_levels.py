"""Fewer levels: ``reproduce --levels`` reaches every composition, and the table comparison reads every interval."""

import json

import pytest

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.levels import compare_results, markdown, interval_cells


def _ci(value: float, low: float, high: float) -> dict:
    return {"value": value, "low": low, "high": high, "protocol": "paired"}


def _write(run, exp: str, data: dict, claims: list[tuple[str, bool | None]]) -> None:
    d = run / "results" / exp
    d.mkdir(parents=True)
    entry = {"data": data, "claims": [{"claim": c, "holds": h, "evidence": ""} for c, h in claims]}
    (d / "result.json").write_text(json.dumps(entry))


def test_every_interval_of_a_table_is_found_and_checked_against_the_base_runs(tmp_path):
    base = {"rows": [{"mmd": {"A": _ci(0.1, 0.05, 0.15), "B": _ci(0.2, 0.1, 0.3)}, "jerk": 1.2},
                     {"mmd": {"A": _ci(0.0, -0.01, 0.02)}}], "floor": _ci(0.01, 0.0, 0.03), "n": 100}
    fewer = {"rows": [{"mmd": {"A": _ci(0.14, 0.1, 0.2), "B": _ci(0.35, 0.3, 0.4)}, "jerk": 1.3},
                      {"mmd": {"A": _ci(0.0, -0.01, 0.02)}}], "floor": _ci(0.01, 0.0, 0.03), "n": 100}
    assert [p for p, _ in interval_cells(base)] == ["/rows[0]/mmd/A", "/rows[0]/mmd/B", "/rows[1]/mmd/A", "/floor"]
    _write(tmp_path / "base", "table1", base, [("x beats y", True), ("z", None)])
    _write(tmp_path / "k10", "table1", fewer, [("x beats y", False), ("z", None)])
    r = compare_results(tmp_path / "base", tmp_path / "k10", ["table1"])["table1"]
    assert (r["cells"], r["inside"]) == (4, 3)
    assert r["outside"] == [("/rows[0]/mmd/B", 0.35, (0.1, 0.3))]  # 0.35 lies above the base interval's 0.3
    assert r["claims"] == 2 and r["claims_changed"] == [("x beats y", True, False)]
    table = markdown({10: {"table1": r}}, {10: {"stages_s": 4.0, "sampling_s": 1.5}}, {"table1": 50})
    assert "| table1 | 50 | 10 | 3 / 4 | x beats y: True -> False | 4.0 (1.5) |" in table


def test_the_base_levels_are_the_runs_own_for_each_part(tmp_path):
    from motioncomp.study.levels import base_levels

    cfg = {"sampling_steps": 10, "fewshot_steps": 50, "obstacle_steps": None}
    (tmp_path / "results.json").write_text(json.dumps({"meta": {"preset_config": cfg}}))
    assert [base_levels(tmp_path, e) for e in ("table2", "fewshot", "obstacles")] == [10, 50, 10]


def test_levels_reach_every_composition_stage_and_bad_levels_fail_in_one_line(tmp_path):
    from motioncomp.study.cache import Pipeline
    from motioncomp.study.plan import Study
    from motioncomp.study.presets import get_preset

    def steps(levels):
        pipeline = Pipeline(tmp_path, progress=False)
        key = Study(pipeline, get_preset("smoke", levels=levels), "cpu").samples("x", ["reach+x"], [1.0], "blend",
                                                                                 "ula")
        return pipeline.stages[key].config["steps"], pipeline.hash(key)

    (own, h_own), (ten, h_ten) = steps(None), steps(10)
    assert own == get_preset("smoke").sampling_steps and ten == 10 and h_own != h_ten
    for bad in (0, 101, True, 2.5):
        with pytest.raises(MotioncompError, match="--levels must be a whole number from 1 to 100"):
            get_preset("quick", levels=bad)


def test_a_part_at_other_levels_gets_its_own_stage_with_the_same_seed(tmp_path):
    """The quick preset's tables run fewer levels than its few-shot study: the policy samples both read are two
    stages, at each part's levels, drawn with the same seed (so the few-shot numbers are those of before)."""
    import dataclasses

    from motioncomp.study.cache import Pipeline
    from motioncomp.study.plan import Study
    from motioncomp.study.presets import get_preset

    quick = get_preset("quick")
    assert (quick.levels("tables"), quick.levels("fewshot"), quick.levels("obstacles")) == (10, 50, 50)
    assert get_preset("paper").levels("obstacles") is None and get_preset("quick", levels=7).levels("fewshot") == 7
    pipeline = Pipeline(tmp_path, progress=False)
    study = Study(pipeline, dataclasses.replace(get_preset("smoke"), sampling_steps=10, fewshot_steps=50), "cpu")
    tables, fewshot = (study.samples("policy reach+x", ["reach+x"], [1.0], "product", "ddpm", part=p)
                       for p in ("tables", "fewshot"))
    a, b = pipeline.stages[tables].config, pipeline.stages[fewshot].config
    assert tables != fewshot and (a["steps"], b["steps"]) == (10, 50) and a["seed"] == b["seed"]
