"""`motioncomp reproduce --preset smoke`: every experiment lands in results.json and the report, and a rerun reuses it all.

One smoke run per session (module-scoped fixture) through the CLI entry point, then a second run
into the same directory. Unit tests of the stage cache run on toy stages.
"""

import json
import time
from pathlib import Path

import numpy as np
import pytest

from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.cache import LOG_FILE, STAGE_FILE, Pipeline, Stage
from motioncomp.study.reproduce import EXPERIMENTS, select_experiments


def _stage_log(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / LOG_FILE).read_text().splitlines()]


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    from motioncomp.cli.main import main

    out = tmp_path_factory.mktemp("reproduce") / "run"
    t0 = time.perf_counter()
    main(["reproduce", "--preset", "smoke", "--out", str(out), "--no-progress", "--threads", "1"])
    first = time.perf_counter() - t0
    n_first = len(_stage_log(out))
    weights = sorted((out / "policies").glob("*/model.safetensors"))
    mtimes = {p: p.stat().st_mtime_ns for p in weights}
    t0 = time.perf_counter()
    main(["reproduce", "--preset", "smoke", "--out", str(out), "--no-progress", "--threads", "1"])
    second = time.perf_counter() - t0
    return {"out": out, "first_s": first, "second_s": second, "second_log": _stage_log(out)[n_first:],
            "mtimes": mtimes}


@pytest.mark.slow
def test_results_hold_every_experiment(smoke):
    results = json.loads((smoke["out"] / "results.json").read_text())
    assert list(results["experiments"]) == list(EXPERIMENTS)
    for name, exp in results["experiments"].items():
        assert exp["tables"] and all(t["rows"] for t in exp["tables"]), name
        assert exp["claims"], name
        for c in exp["claims"]:
            assert c["holds"] in (True, False, None) and c["evidence"], (name, c)
        for f in exp["figures"] + exp.get("videos", []):
            path = smoke["out"] / f
            assert path.is_file() and path.stat().st_size > 0, (name, f)
    exps = results["experiments"]
    # Table I: 2 modes x 2 samplers, each with three CI-carrying MMDs that name their protocol.
    rows = exps["table1"]["tables"][0]["rows"]
    assert [(r[0], r[1]) for r in rows] == [(m, s) for m in ("product", "blend") for s in ("ddpm", "ula")]
    for r in rows:
        for cell in r[2:5]:
            assert cell["low"] <= cell["high"] and cell["protocol"] == "paired"
        assert 0.0 <= r[5] <= 1.0
    assert rows[0][-3:] == [0.055, 0.056, 0.0578] and rows[1][-3:] == [0.0518, 0.0529, 0.061]
    assert all(r[7] > 0 and r[8] > 0 for r in rows)  # jerk ratio and duration ratio against the +X ground truth
    ex = exps["executability"]["data"]["rows"]
    assert {r["experiment"] for r in ex} == {"table1", "table2", "fig4", "fig5"} and len(ex) == len({
        (r["experiment"], r["set"]) for r in ex})
    assert all(0.0 <= r["execution"]["fraction_executable"] <= 1.0 and r["outside_limits"] == 0 for r in ex)
    # Sets judged against a pure reach (the Table I compositions against +X, the reach policy) get end points.
    reach = {(r["experiment"], r["set"]) for r in ex if r["endpoint"]}
    assert {("table1", "product ddpm"), ("table2", "policy reach")} <= reach and ("table2", "policy circle") not in reach
    assert all(0 <= r["endpoint"]["off_axis_median"] <= r["endpoint"]["off_axis_p95"] for r in ex if r["endpoint"])
    # Table II: every w for each sampler and interpolate-config.
    t2 = exps["table2"]["tables"][0]["rows"]
    assert sorted({r[0] for r in t2}) == ["ddpm", "interpolate-config", "ula"]
    assert [r[1] for r in t2 if r[0] == "ddpm"] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert {r[0] for r in exps["fig4"]["tables"][0]["rows"]} == {"circle-yz", "circle-yz@-y"}
    assert {r[0] for r in exps["fig5"]["tables"][0]["rows"]} == {"circle-xy@-y", "circle-xy@+y"}
    assert results["meta"]["preset"] == "smoke" and results["meta"]["stage_seeds"]


@pytest.mark.slow
def test_fewshot_reports_every_method_per_target_and_k_with_verdicts_against_both_baselines(smoke):
    exp = json.loads((smoke["out"] / "results.json").read_text())["experiments"]["fewshot"]
    rows = exp["tables"][0]["rows"]
    # T1 runs the k curve (k = 2, 5; a, a', c, d, b, e each); T2, T3 k = 5; T4 (three bases) has no oracle.
    assert [r[0].split()[0] for r in rows] == ["T1"] * 12 + ["T2"] * 6 + ["T3"] * 6 + ["T4"] * 5
    assert sorted({r[1] for r in rows if r[0].startswith("T1")}) == [2, 5]
    assert all(r[3]["low"] <= r[3]["high"] and r[6]["low"] <= r[6]["high"] for r in rows)
    verdicts = exp["tables"][1]["rows"]
    assert len(verdicts) == 2 * 4 + 3 * 4 and {r[2] for r in verdicts} == {"c vs a", "c vs a′", "d vs a", "d vs a′"}
    assert {r[-1] for r in verdicts} <= {"reproduced", "did not reproduce", "inconclusive"}
    t4 = exp["data"]["targets"]["T4"]["fits"]["k5 d0"]
    assert len(t4["c"]["weights"]) == 3 and len(t4["d"]["weights"]) == 4 and abs(sum(t4["d"]["weights"]) - 1) < 1e-9
    assert any("circle-yz" in c["claim"] and c["claim"].startswith("T4") for c in exp["claims"])
    assert any(c["claim"].startswith("T1, k = 2") and "from scratch" in c["claim"] for c in exp["claims"])
    assert "results/fewshot/curve_T1.png" in exp["figures"]
    assert (smoke["out"] / "report.md").read_text().count("Few-shot skills") == 1


@pytest.mark.slow
def test_obstacle_study_saves_its_scenes_and_judges_each_method_per_scene(smoke):
    from motioncomp.scene import scene_from_dict

    exp = json.loads((smoke["out"] / "results.json").read_text())["experiments"]["obstacles"]
    for setting, fams in exp["data"]["settings"].items():
        saved = json.loads((smoke["out"] / "obstacles" / setting / "scenes.json").read_text())
        for fam, per in fams.items():
            scenes = [scene_from_dict(d) for d in saved[fam]["scenes"]]  # valid scene files
            assert len(scenes) == len(saved[fam]["starts"]) and all(r["n"] == len(scenes) for r in per.values())
            for r in per.values():
                assert 0 <= r["referee_free"]["low"] <= r["referee_free"]["value"] <= r["referee_free"]["high"] <= 1
    assert {r[0] for r in exp["tables"][0]["rows"]} == {"reach", "spiral", "product"}


@pytest.mark.slow
def test_report_files_exist(smoke):
    out = smoke["out"]
    md, html = (out / "report.md").read_text(), (out / "report.html").read_text()
    assert "## What reproduced and what didn't" in md and "0.0578" in md
    for name in ("Table I", "Table II", "Fig. 2", "Fig. 4", "Fig. 5"):
        assert name in md
    assert html.count("data:image/png;base64,") >= 10 and "<video" in html
    # The scoreboard comes first and every claim of every experiment carries its scoreboard fields.
    assert html.index("id='scoreboard'") < html.index("id='exp-toy2d'")
    claims = [c for e in json.loads((out / "results.json").read_text())["experiments"].values() for c in e["claims"]]
    assert claims and all(c["short"] and c["ours"] is not None and "paper" in c for c in claims)
    assert html.count("class='badge ") == len(claims) + 3  # one per row, plus the three counts
    assert list((out / "videos").rglob("*.mp4"))
    # After the experiments, each trained policy's loss curves: one figure, a row per policy the study trained.
    from motioncomp.study.layout import slug

    training = json.loads((out / "results.json").read_text())["training"]
    figure = training["figures"][0]
    assert (out / figure).is_file() and (out / figure).stat().st_size > 0
    assert f"![training_curves]({figure})" in md and md.index("## Training") > md.index("## Table I")
    assert "<section id='exp-training'><h2>Training</h2>" in html and figure in html
    rows = training["tables"][0]["rows"]
    assert sorted(slug(r[0]) for r in rows) == sorted(p.name for p in (out / "policies").iterdir())
    assert all(r[1] > 0 and r[2] > 0 for r in rows)


@pytest.mark.slow
def test_ground_truths_share_the_samples_initial_states(smoke):
    from motioncomp.trajectories import load_trajectories

    out = smoke["out"]
    q0 = np.load(out / "eval" / "q0" / "q0.npy")
    composed = load_trajectories(out / "samples" / "table1ABproduct" / "ula" / "set.npz")
    draws = [load_trajectories(out / "gt" / "reach+x" / f"draw{d}" / "set.npz") for d in (0, 1)]
    for ts in (composed, *draws):
        np.testing.assert_allclose(ts.q0, q0, atol=1e-6)
    assert not np.allclose(draws[0].q[:, 1:], draws[1].q[:, 1:])  # two different draws


@pytest.mark.slow
def test_second_run_reuses_everything(smoke):
    statuses = {e["stage"]: e["status"] for e in smoke["second_log"]}
    assert statuses and set(statuses.values()) == {"reused"}
    assert all(p.stat().st_mtime_ns == t for p, t in smoke["mtimes"].items()) and smoke["mtimes"]
    assert smoke["second_s"] < 0.5 * smoke["first_s"]
    runs = [json.loads(line) for line in (smoke["out"] / "runs.jsonl").read_text().splitlines()]
    assert [(r["whole"], r["reused"] == 0, r["ran"] == 0) for r in runs] == [(True, True, False), (True, False, True)]
    assert abs(runs[0]["wall_s"] - smoke["first_s"]) < 0.5 and runs[1]["wall_s"] <= smoke["second_s"]


def test_changed_config_reruns_only_downstream(tmp_path):
    calls = []

    def make(key, value, deps=()):
        def run(ctx):
            calls.append(key)
            (ctx.dir / "out.txt").write_text(str(value))
            return {"value": value}

        return Stage(key, key, {"value": value}, run, deps=deps)

    def plan(a_value):
        p = Pipeline(tmp_path, log=lambda s: None)
        p.add(make("a", a_value))
        p.add(make("b", 2))
        p.add(make("c", 3, deps=("a",)))
        return p

    plan(1).run()
    assert calls == ["a", "b", "c"]
    plan(1).run()
    assert calls == ["a", "b", "c"]
    p = plan(10)
    p.run()
    assert calls[3:] == ["a", "c"] and p.status == {"a": "ran", "b": "reused", "c": "ran"}
    assert (tmp_path / "a" / "out.txt").read_text() == "10"


def test_interrupted_stage_restarts_and_resumable_stage_resumes(tmp_path):
    seen = []

    def flaky(ctx):
        seen.append(ctx.resume)
        (ctx.dir / "partial").write_text("x")
        if len(seen) == 1:
            raise KeyboardInterrupt
        return {}

    for resumable in (True, False):
        seen.clear()
        root = tmp_path / str(resumable)
        for _ in range(2):
            p = Pipeline(root, log=lambda s: None)
            p.add(Stage("s", "s", {"v": 1}, flaky, resumable=resumable))
            try:
                p.run()
            except KeyboardInterrupt:
                assert not (root / "s" / STAGE_FILE).exists()
        assert seen == [False, resumable]
        assert (root / "s" / STAGE_FILE).is_file()


def test_select_experiments_and_bad_names():
    assert select_experiments(None) == list(EXPERIMENTS)
    assert select_experiments("table3,table1") == ["table1", "fig4", "fig5"]
    with pytest.raises(MotioncompError, match="unknown experiment 'table9'"):
        select_experiments("table9")


def test_cli_rejects_unknown_experiment(tmp_path, capsys):
    from motioncomp.cli.main import main

    with pytest.raises(SystemExit) as e:
        main(["reproduce", "--preset", "smoke", "--out", str(tmp_path / "x"), "--only", "nope"])
    assert e.value.code == 2 and "unknown experiment 'nope'" in capsys.readouterr().err


def _ee_set(displacements: np.ndarray, states: int = 5):
    from motioncomp.trajectories import TrajectorySet

    s = np.linspace(0, 1, states)[None, :, None]
    ee = 0.5 + s * np.asarray(displacements, dtype=np.float64)[:, None, :]
    return TrajectorySet(q=np.zeros(ee.shape[:2] + (7,)), ee=ee)


def test_directions_lengths_and_nearest_mode():
    from motioncomp.study.measures import direction_summary, directions, is_monotone, nearest_reference

    ts = _ee_set([[0.2, 0.01, 0.0], [0.0, -0.1, 0.02], [0.15, -0.05, 0.0], [0.0, 0.0, -0.3]])
    assert directions(ts).tolist() == ["+x", "-y", "+x", "-z"]
    d = direction_summary(ts, "+x")
    assert d["fraction"] == 0.5 and d["per_direction"]["-z"] == 0.25
    assert np.isclose(d["mean_length_along_m"], np.mean([np.hypot(0.2, 0.01), np.hypot(0.15, 0.05)]))
    x_refs, y_refs = _ee_set([[0.2, 0, 0], [0.18, 0, 0]]), _ee_set([[0, 0.2, 0], [0, 0.22, 0]])
    near = nearest_reference(_ee_set([[0.19, 0.02, 0], [0.02, 0.19, 0], [0.03, 0.21, 0]]), {"x": [x_refs], "y": [y_refs]})
    assert np.isclose(near["fraction"]["x"], 1 / 3) and np.isclose(near["fraction"]["y"], 2 / 3)
    assert near["assigned"] == ["x", "y", "y"]
    assert is_monotone([3, 2, 1], increasing=False) and not is_monotone([1, 3, 2], increasing=True)


def test_mode_overlap_gaps_nearest_mode_and_agreement():
    from motioncomp.study.measures import agreement, gaps, mode_overlap
    from motioncomp.trajectories import TrajectorySet

    rng = np.random.default_rng(0)
    q0 = rng.normal(size=(4, 7))
    ramp = np.linspace(0, 1, 6)[None, :, None]

    def joint_set(step):  # q_t = q0 + ramp * step, ee = start-relative x of the first joint's move
        q = q0[:, None] + ramp * np.asarray(step)[:, None, :]
        return TrajectorySet(q=q, ee=np.concatenate([q[..., :1], np.zeros(q.shape[:2] + (2,))], -1))

    e0, e1 = np.eye(7)[0], np.eye(7)[1]
    circle = joint_set(np.tile(0.2 * e0, (4, 1)))
    near = joint_set(np.tile(0.1 * e0, (4, 1)))  # 0.1 rad short along the circle's joint
    far = joint_set(np.stack([0.2 * e1, 0.2 * e1, 0.2 * e1, 0.199 * e0]))  # the last row nearly equals the circle
    g = gaps(near, circle)
    assert np.allclose(g["joint"], ((0.1 * ramp[0, :, 0]) ** 2).mean() / 7)  # one joint of seven differs
    assert np.allclose(g["task"], ((0.1 * ramp[0, :, 0]) ** 2).mean())
    ov = mode_overlap({"near": near, "far": far}, circle)
    assert ov["nearest_joint"] == "near" and ov["nearest_task"] == "near"
    assert ov["picks_joint"] == ["near", "near", "near", "far"]
    assert agreement(["near", "far", "near", "far"], ov["picks_joint"]) == 0.75
    with pytest.raises(MotioncompError, match="same initial states"):
        gaps(near, TrajectorySet(q=circle.q + 0.5, ee=circle.ee))


def test_mode_predictions_and_ground_truth_specs():
    from motioncomp.data.spec import parse_spec
    from motioncomp.study.experiments.modes import EXPERIMENTS, predicted_mode, superposition
    from motioncomp.study.experiments.table2 import scaled_spec

    predicted = {(name, c): predicted_mode(exp["multi"].split("|"), c)
                 for name, exp in EXPERIMENTS.items() for c in exp["circles"]}
    assert predicted == {("fig4", "circle-yz"): "reach+y", ("fig4", "circle-yz@-y"): "reach+x",
                         ("fig5", "circle-xy@-y"): "reach-y", ("fig5", "circle-xy@+y"): "reach+x"}
    assert scaled_spec(0.0) == "circle-yz" and scaled_spec(1.0) == "reach+x"
    spec = parse_spec(scaled_spec(0.25))
    assert [t.scale for t in spec.parts[0].terms] == [0.25, 0.75]
    spec = parse_spec(superposition("reach-y", "circle-xy@+y", (0.5, 0.5)))
    assert [t.primitive.name for t in spec.parts[0].terms] == ["reach-y", "circle-xy@+y"]


@pytest.mark.slow
def test_sampler_quality_bench_reads_a_reproduce_run(smoke, tmp_path):
    from motioncomp.bench.quality import bench_sampler_quality, quality_rows, quality_section
    from motioncomp.study.layout import RunLayout

    configs = {"ddpm-100": ("ddpm", None, {}, "fp32"), "ddim-4 bf16": ("ddim", 4, {}, "bf16"),
               "ula-4 levels, K=2": ("ula", 4, {"mcmc_steps": 2}, "fp32")}
    r = bench_sampler_quality(RunLayout(smoke["out"]), configs=configs, n_boot=20, log=lambda s: None)
    rows = r["rows"]
    assert [rows[k]["evaluations"] for k in configs] == [100, 4, 4 + 2 * 2]  # ula: Langevin on levels t < 50
    assert rows["ddim-4 bf16"]["evaluation_ratio"] == pytest.approx(0.04)
    # its own value lies in its own interval: outside the 2.5-97.5% range of 20 centred replicates with p ~ 4e-5
    assert rows["ddpm-100"]["mmd_spiral_within_ddpm100_ci"]
    for row in rows.values():
        for key in ("mmd_spiral", "mmd_scaled"):
            m = row[key]
            assert m["protocol"] == "paired" and m["low"] <= m["high"] and m["n"] == r["n"]
    assert len(quality_rows(r)) == len(configs) + 2  # plus the two noise floors
    with pytest.raises(MotioncompError, match="no finished reproduce run"):
        bench_sampler_quality(RunLayout(tmp_path))
    section = quality_section(r)  # what BENCHMARKS.md gets: a header row and one line per config and floor
    table = [line for line in section.splitlines() if line.startswith("| ")]
    assert "MMD-FK to spiral" in table[0] and len(table) == 1 + len(configs) + 2
    assert table[2].startswith("| ddim-4 bf16 | 4 (0.04x) |")
    assert quality_section({"skipped": "no run"}) == "Sampler quality: skipped (no run)."


@pytest.mark.slow
def test_levels_quality_bench_scores_one_set_of_samples_at_each_gamma(smoke):
    from motioncomp.bench.levels import bench_levels_quality, inside_reference, levels_section
    from motioncomp.study.layout import RunLayout

    r = bench_levels_quality(RunLayout(smoke["out"]), levels=(4,), samplers=("ddim",), gammas=(1.0, 100.0),
                             n_boot=20, log=lambda s: None)
    assert list(r["gammas"]) == ["1", "100"]
    wide, narrow = (r["gammas"][g]["rows"] for g in ("1", "100"))
    assert list(wide) == ["ddpm-100", "ddim-4"] and wide["ddim-4"]["evaluations"] == 4
    assert wide["ddim-4"]["seconds"] == narrow["ddim-4"]["seconds"]  # the same samples, scored twice
    assert wide["ddim-4"]["mmd_spiral"]["value"] != narrow["ddim-4"]["mmd_spiral"]["value"]
    # its own value lies in its own interval (see above) at both widths
    assert inside_reference(r, "ddpm-100")
    table = [line for line in levels_section(r).splitlines() if line.startswith("| ")]
    assert "γ=100: to spiral" in table[0] and len(table) == 1 + 2 + 1  # header, 2 configs, the floors



@pytest.mark.slow
def test_table1_sampler_bench_reads_a_reproduce_run(smoke, tmp_path):
    from motioncomp.bench.table1_samplers import bench_table1_samplers, table1_section
    from motioncomp.study.layout import RunLayout

    configs = {"ddpm-4": ("ddpm", 4, {}), "ula-4, K=2": ("ula", 4, {"mcmc_steps": 2}),
               "smc-4, 2 particles": ("smc", 4, {"particles": 2, "levels": (0, 99)})}
    r = bench_table1_samplers(RunLayout(smoke["out"]), configs=configs, n_boot=20, log=lambda s: None)
    rows = r["rows"]
    # ula: K = 2 Langevin steps on the grid levels t < 50 (2 of 4); smc: U-HMC moves (2 x 2 leapfrog) at every
    # level, 2 particles
    assert [rows[k]["evals_per_sample"] for k in configs] == [4, 4 + 2 * 2, 2 * (4 + 4 * 2 * 2)]
    assert r["demo_length_m"] > 0.05 and r["floor"]["protocol"] == "paired"
    for row in rows.values():
        assert row["mmd_x"]["low"] <= row["mmd_x"]["high"] and row["length_m"] > 0 and row["jerk_ratio"] > 0
        assert 0 <= row["off_axis_median_m"] <= row["off_axis_p95_m"]
    table = [line for line in table1_section(r).splitlines() if line.startswith("| ")]
    assert "MMD-FK to +X" in table[0] and len(table) == 1 + len(configs) and table[1].startswith("| ddpm-4 | 4 |")
    with pytest.raises(MotioncompError, match="no finished reproduce run"):
        bench_table1_samplers(RunLayout(tmp_path))

@pytest.mark.slow
def test_samplers_option_adds_only_the_new_samplers_stages(smoke, tmp_path):
    import shutil

    from motioncomp.cli.main import main

    out = tmp_path / "run"
    shutil.copytree(smoke["out"], out)
    n_before = len(_stage_log(out))
    main(["reproduce", "--preset", "smoke", "--out", str(out), "--only", "table1", "--samplers", "ddpm,smc",
          "--no-progress", "--threads", "1"])
    ran = {r["stage"] for r in _stage_log(out)[n_before:] if r["status"] == "ran"}
    assert not any(k.startswith(("policies/", "data/", "gt/")) for k in ran), ran
    assert {"samples/table1ABproduct/smc", "samples/table1ABblend/smc"} <= ran
    assert not any(k.endswith("/ddpm") for k in ran if k.startswith("samples/")), ran
    rows = json.loads((out / "results.json").read_text())["experiments"]["table1"]["tables"][0]["rows"]
    assert [(r[0], r[1]) for r in rows] == [(m, s) for m in ("product", "blend") for s in ("ddpm", "smc")]


@pytest.mark.slow
def test_load_set_reads_a_run_root_given_as_path_or_str(smoke):
    from motioncomp.study.layout import load_set
    from motioncomp.trajectories import load_trajectories

    key = "gt/reach+x/draw0"
    want = load_trajectories(smoke["out"] / key / "set.npz").q
    for root in (smoke["out"], str(smoke["out"])):  # a Path's own .root is "/", not the run
        got = load_set(root, key).q
        assert got.shape == want.shape == (8, *want.shape[1:]) and np.array_equal(got, want)


TIMING_META = ("machine", "machine_info", "timings", "total_s")


TIMING_COLUMNS = ("seconds", "s / sample")  # wall-clock columns of the report's tables


def _timing_free(obj):
    """``obj`` (a results.json) without timings and machine: meta's, every "seconds" key, timing table column and
    timed claim."""
    if isinstance(obj, dict):
        if obj.get("timed"):  # a claim judged on wall-clock seconds
            return {"timed": True}
        if "columns" in obj and "rows" in obj and set(TIMING_COLUMNS) & set(obj["columns"]):
            keep = [i for i, c in enumerate(obj["columns"]) if c not in TIMING_COLUMNS]
            obj = {**obj, "columns": [obj["columns"][i] for i in keep], "rows": [[r[i] for i in keep] for r in obj["rows"]]}
        return {k: _timing_free(v) for k, v in obj.items() if k != "seconds"}
    return [_timing_free(v) for v in obj] if isinstance(obj, list) else obj


@pytest.mark.slow
def test_ray_executor_gives_the_local_results_and_a_local_rerun_reuses_them(smoke, tmp_path):
    pytest.importorskip("ray", reason="ray is not installed (pip install -e '.[ray]')")
    from motioncomp.cli.main import main
    from motioncomp.study.reproduce import reproduce

    out = tmp_path / "ray"
    main(["reproduce", "--preset", "smoke", "--out", str(out), "--no-progress", "--threads", "1",
          "--executor", "ray", "--ray-cpus", "2"])
    local, ray = (json.loads((d / "results.json").read_text()) for d in (smoke["out"], out))
    for doc in (local, ray):
        doc["meta"] = {k: v for k, v in doc["meta"].items() if k not in TIMING_META}
    assert list(ray["experiments"]) == list(EXPERIMENTS)
    assert _timing_free(ray) == _timing_free(local)  # every table, claim and number
    again = reproduce("smoke", out, threads=1, progress=False, log=lambda s: None)
    assert set(again["stages"].values()) == {"reused"}


@pytest.mark.slow
def test_plan_only_prints_the_critical_path_and_the_scaling_bounds(smoke, capsys):
    import re

    from motioncomp.cli.main import main

    capsys.readouterr()
    main(["reproduce", "--preset", "smoke", "--out", str(smoke["out"]), "--plan-only", "--device", "cpu"])
    text = capsys.readouterr().out
    n, total, critical = re.search(r"(\d+) stages, ([\d.]+) s of recorded compute; critical path ([\d.]+) s", text).groups()
    meta = json.loads((smoke["out"] / "results.json").read_text())["meta"]
    assert abs(float(total) - meta["total_s"]) < 0.2 and "no recorded time" not in text  # the report's own sum
    rows = [[float(x) for x in line.split()] for line in text.splitlines() if re.fullmatch(r"\s*\d+(\s+[\d.]+){4}", line)]
    assert [r[0] for r in rows] == [1, 2, 4, 8, 16] and rows[0][2] == rows[0][4] == 1.0
    for w, bound_s, bound_x, greedy_s, greedy_x in rows:
        assert bound_s >= float(critical) - 0.1 and greedy_s >= bound_s - 0.1 and bound_x <= w + 1e-9
    assert all(a[2] <= b[2] for a, b in zip(rows, rows[1:]))


@pytest.mark.slow
def test_fit_bench_times_two_and_three_policies_with_and_without_dse(smoke):
    from motioncomp.bench.fit import bench_fit, fit_section
    from motioncomp.study.layout import RunLayout

    sizes = {"samples": 4, "steps": 2, "budget": 3, "finetune_steps": 2}
    r = bench_fit(RunLayout(smoke["out"]), log=lambda s: None, k=2, sizes=sizes)
    assert list(r["rows"]) == ["2 policies", "2 policies + few-shot (DSE)", "3 policies", "3 policies + few-shot (DSE)"]
    for name, row in r["rows"].items():
        assert 1 <= row["evaluations"] <= 3 and row["seconds"] > 0 and (row["finetune_s"] > 0) == ("DSE" in name)
    assert fit_section(r).count("\n| ") == 5  # header and four rows
