"""The benchmark plumbing: bench rewrites only its marked block of BENCHMARKS.md, timings are medians, the matmul
peak is sane."""

import itertools
import json

import pytest

from motioncomp.bench.common import matmul_peak_gflops, median_time
from motioncomp.bench.markdown import BEGIN, END, HEADER, check_block, render_rows, replace_block
from motioncomp.runtime.errors import MotioncompError

HAND_TOP = "# Benchmarks\n\nHand-maintained tables.\n\n| area | value |\n|---|---|\n| fit | 14.8 s  |\n\n"
HAND_BOTTOM = "\n## Notes\n\nwritten by hand, trailing spaces kept:   \n"


def test_replace_block_rewrites_only_the_block_and_keeps_the_hand_text_byte_for_byte(tmp_path):
    path = tmp_path / "BENCHMARKS.md"
    path.write_bytes((HAND_TOP + BEGIN + "\n## old run\n\nold numbers\n" + END + HAND_BOTTOM).encode())
    table = render_rows([("fk", "900k/s", ">= 200k/s", "yes")])
    replace_block(path, "## new run\n\n" + table)
    text = path.read_bytes().decode()
    assert text == HAND_TOP + BEGIN + "\n## new run\n\n" + table + "\n" + END + HAND_BOTTOM
    replace_block(path, "## newer run\n\nx\n")  # a second run replaces the first, nothing accumulates
    assert path.read_text() == HAND_TOP + BEGIN + "\n## newer run\n\nx\n" + END + HAND_BOTTOM


def test_replace_block_appends_a_missing_block_and_creates_a_missing_file(tmp_path):
    path = tmp_path / "BENCHMARKS.md"
    path.write_text(HAND_TOP.rstrip("\n"))  # no trailing newline: the hand text still stays a prefix
    replace_block(path, "## run\n\nfirst")
    assert path.read_text() == HAND_TOP.rstrip("\n") + "\n\n" + BEGIN + "\n## run\n\nfirst\n" + END + "\n"
    fresh = tmp_path / "new.md"
    replace_block(fresh, "## run\n\nfirst")
    assert fresh.read_text() == HEADER + "\n" + BEGIN + "\n## run\n\nfirst\n" + END + "\n"


@pytest.mark.parametrize("markers", [BEGIN, END, END + "\n" + BEGIN, BEGIN + BEGIN + END])
def test_damaged_markers_are_a_one_line_error_and_the_file_is_left_alone(tmp_path, markers):
    path = tmp_path / "BENCHMARKS.md"
    path.write_text(HAND_TOP + markers + HAND_BOTTOM)
    before = path.read_bytes()
    with pytest.raises(MotioncompError, match="fix the markers by hand"):
        check_block(path)
    with pytest.raises(MotioncompError, match="fix the markers by hand"):
        replace_block(path, "## run")
    assert path.read_bytes() == before


def minimal_result() -> dict:
    """The smallest bench result that write_benchmarks renders."""
    return {"date": "2026-01-02T03:04:05", "quick": True, "device": "cpu",
            "machine": {"processor": "CPU", "cores": 2, "torch": "2.x", "python": "3.11"},
            "peak": {"gflops": 100.0, "threads": 2}, "fk": {"points_configs_per_s": 3e5},
            "generate": {"median_s": 2.0}, "mmd": {"mmd_fk_median_s": 0.3},
            "training_cpu": {"rows": 12, "samples_per_s": 4000.0, "train_gflops": 50.0, "fraction_of_peak": 0.5,
                             "projected_train_s": 40.0},
            "eval_cost": {"N2_models_ratio": 0.97, "N3_models_ratio": 0.98},
            "sampling": {"trajectories_per_s": {"ddpm_N1": 146.0}}, "reproduce": None}


def test_write_benchmarks_puts_the_run_in_the_block_and_the_raw_numbers_in_json(tmp_path):
    import json

    from motioncomp.bench.summary import write_benchmarks

    result = minimal_result()
    path = tmp_path / "BENCHMARKS.md"
    path.write_text(HAND_TOP + BEGIN + "\nstale\n" + END + HAND_BOTTOM)
    write_benchmarks(result, path, tmp_path / "bench.json")
    text = path.read_text()
    assert text.startswith(HAND_TOP + BEGIN + "\n## Latest `motioncomp bench`: 2026-01-02T03:04:05 — CPU, 2 cores")
    assert text.endswith(END + HAND_BOTTOM) and "stale" not in text
    assert "| FK control points | 300k configs/s | >= 200k/s on one core | yes |" in text
    assert json.loads((tmp_path / "bench.json").read_text())["fk"] == {"points_configs_per_s": 3e5}


def test_the_repository_benchmarks_file_has_one_bench_block():
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "BENCHMARKS.md"
    text = path.read_text()
    check_block(path)
    assert text.count(BEGIN) == 1 and text.index(BEGIN) < text.index(END)


def test_median_time_is_the_median_of_the_timed_calls():
    counter = itertools.count()
    calls = []
    r = median_time(lambda: calls.append(next(counter)), repeats=5, warmup=2)
    assert len(calls) == 7 and r["repeats"] == 5 and len(r["times"]) == 5
    assert r["min_s"] <= r["median_s"] <= r["max_s"]
    assert sorted(r["times"])[2] == r["median_s"]


def test_matmul_peak_is_positive_and_counts_flops():
    r = matmul_peak_gflops(n=128, repeats=3)
    assert r["gflops"] > 0.1 and r["n"] == 128
    # 4 matmuls of 2 n^3 flops in the median time
    assert abs(r["gflops"] - 4 * 2 * 128**3 / r["median_s"] / 1e9) < 1e-6


@pytest.mark.slow
def test_training_flops_count_the_rows_the_network_sees():
    from motioncomp.bench.training import bench_training
    from motioncomp.diffusion.representation import DEFAULT_COEFFS
    from motioncomp.model.dit import DiT1D
    from motioncomp.model.presets import get_model_preset

    r = bench_training("tiny", window=2, repeats=2, batch_size=4, threads=1)
    # the default representation's control points, not the trajectory's 64 states
    flops = DiT1D(get_model_preset("tiny").model_config(DEFAULT_COEFFS, 7)).flops_per_sample()
    assert r["rows"] == DEFAULT_COEFFS and r["forward_mflops_per_sample"] == flops / 1e6
    assert abs(r["train_gflops"] - 3 * flops * r["samples_per_s"] / 1e9) < 1e-9


def test_sampling_benches_build_policies_in_the_representation_asked_for():
    from motioncomp.bench.summary import _composed_rows
    from motioncomp.bench.sampling import random_policies
    from motioncomp.diffusion.representation import DEFAULT_COEFFS

    new, old = random_policies(1, "tiny", kind="bspline")[0], random_policies(1, "tiny")[0]
    assert new.event_shape == (DEFAULT_COEFFS, 7) and old.event_shape == (64, 7)
    rows = _composed_rows({"representation": "bspline", "rows": 12, "median_s": 9.0, "bf16_median_s": 3.0},
                          lambda b: "yes" if b else "no")
    assert [r[0] for r in rows] == ["250 composed trajectories, 2 policies (bspline, 12 rows), ddpm-100, fp32",
                                    "250 composed trajectories, 2 policies (bspline, 12 rows), ddpm-100, bf16 networks"]
    assert [r[3] for r in rows] == ["no", "yes"]


def test_constraint_bench_geometry_rows_equal_mujoco():
    """The constraints bench's equality table: differentiable FK, the sphere Jacobian and every distance vs MuJoCo."""
    import re

    from motioncomp.bench.constraints import equality

    rows = equality(n=5)
    assert len(rows) == 7  # positions, rotations, Jacobian, sphere/box/capsule, plane
    errors = [float(re.findall(r"\| ([0-9.e+-]+)(?: m)? \|$", r)[0]) for r in rows]
    assert max(errors) < 1e-9, rows


def test_level_configs_put_the_yardstick_first_and_cover_every_sampler_and_count():
    from motioncomp.bench.levels import level_configs

    configs = level_configs((20, 10), ("ddpm", "ddim"))
    assert list(configs) == ["ddpm-100", "ddpm-10", "ddpm-20", "ddim-10", "ddim-20"]
    assert configs["ddim-20"] == ("ddim", 20, {}, "fp32")
    assert list(level_configs((100, 10), ("ddpm",))) == ["ddpm-100", "ddpm-10"]  # ddpm-100 once


@pytest.mark.slow
def test_composed_levels_floor_scales_with_the_levels():
    from motioncomp.bench.levels import bench_composed_levels

    r = bench_composed_levels(n=3, levels=(2, 4), samplers=("ddim",), repeats=1, peak_n=128)
    c = r["configs"]
    assert list(c) == ["ddpm-100", "ddim-2", "ddim-4"] and r["rows_per_sample"] == 12
    assert c["ddpm-100"]["flop_floor_s"] == pytest.approx(50 * c["ddim-2"]["flop_floor_s"])
    for row in c.values():
        assert row["floor_ratio"] == pytest.approx(row["median_s"] / row["flop_floor_s"])
        assert row["cpu_floor_ratio"] == pytest.approx(row["cpu_median_s"] / row["cpu_flop_floor_s"])


def test_the_levels_target_is_the_fastest_configuration_inside_ddpm100s_interval(tmp_path):
    from motioncomp.bench.levels import levels_rows, levels_target
    from motioncomp.bench.run import composed_target_s
    from motioncomp.bench.summary import write_benchmarks

    def row(s: float) -> dict:
        return {"median_s": 3 * s, "flop_floor_s": s, "floor_ratio": 3.0, "cpu_median_s": s,
                "cpu_flop_floor_s": s / 2, "cpu_floor_ratio": 2.0}

    speed = {"n": 250, "representation": "bspline", "rows_per_sample": 12, "threads": 1,
             "configs": {"ddpm-100": row(1.0), "ddim-2": row(0.1 / 3), "ddim-4": row(0.2 / 3)}}
    # ddim-2 falls outside ddpm-100's interval at the second gamma, ddim-4 lies inside at both
    inside = {"mmd_spiral_within_ddpm100_ci": True, "mmd_scaled_within_ddpm100_ci": True}
    outside = {**inside, "mmd_scaled_within_ddpm100_ci": False}
    quality = {"gammas": {"1": {"rows": {"ddpm-100": inside, "ddim-2": inside, "ddim-4": inside}},
                          "100": {"rows": {"ddpm-100": inside, "ddim-2": outside, "ddim-4": inside}}}}
    t = levels_target(speed, quality, 1.0)
    assert (t["config"], t["met"], t["miss_s"]) == ("ddim-4", True, 0.0) and t["median_s"] == pytest.approx(0.2)
    assert levels_target(speed, None, 1.0)["config"] == "ddim-2"  # speed alone
    missed = levels_target(speed, quality, 0.15)
    assert (missed["config"], missed["met"]) == ("ddim-4", False) and missed["miss_s"] == pytest.approx(0.05)
    rows = levels_rows(speed, t)
    assert rows[0][1] == "3.00 s wall = 3.00 x FLOP floor (1.00 s); 1.00 s CPU = 2.00 x (0.50 s)" and rows[0][3] == "**no**"
    assert len(rows) == 4 and rows[-1][1] == "ddim-4: 0.20 s wall (0.07 s CPU)" and rows[-1][3] == "yes"
    assert composed_target_s({"cpu_capability": "AVX512"}) == 1.0 and composed_target_s({"cpu_capability": "AVX2"}) == 3.0
    result = {**minimal_result(), "composed_levels": speed, "levels_target": t, "levels_quality": {"skipped": "no run"}}
    write_benchmarks(result, tmp_path / "B.md")
    text = (tmp_path / "B.md").read_text()
    assert "| 250 composed trajectories, 2 policies: fastest configuration with MMD-FK inside ddpm-100's interval | " \
           "ddim-4: 0.20 s wall (0.07 s CPU) | < 1 s (wall) | yes |" in text
    assert "Fewer levels: skipped (no run)." in text


@pytest.mark.parametrize("levels", [(), (0,), (101,), (10, 2.5)])
def test_bench_levels_outside_the_schedule_are_a_one_line_error(tmp_path, levels):
    from motioncomp.commands.checks import check_bench

    with pytest.raises(MotioncompError, match="--levels must be"):
        check_bench(tmp_path / "B.md", None, False, tmp_path / "run", levels)


def test_the_backend_bench_times_every_choice_and_auto_picks_onnxruntime_for_one_policy_only():
    from motioncomp.bench.backends import CHOICES, bench_backends
    from motioncomp.bench.summary import summary_rows

    out = bench_backends(batches=(2,), experts=(1, 2), steps=2, repeats=1)
    assert [(r["experts"], r["auto_picks"]) for r in out["rows"]] == [(1, "onnxruntime"), (2, "torch")]
    for r in out["rows"]:
        assert set(r["median_s"]) == {name for name, _, _ in CHOICES} and min(r["median_s"].values()) > 0
        assert r["auto_speedup"] == r["median_s"]["torch auto"] / r["median_s"]["auto"]
    fake = {"peak": {"gflops": 1.0, "threads": 1}, "fk": {"points_configs_per_s": 1.0}, "generate": {"median_s": 1.0},
            "mmd": {"mmd_fk_median_s": 1.0}, "training_cpu": {"samples_per_s": 1.0, "train_gflops": 1.0,
                                                              "fraction_of_peak": 0.5, "projected_train_s": 1.0},
            "eval_cost": {"N2_models_ratio": 1.0, "N3_models_ratio": 1.0}, "sampling": {"trajectories_per_s": {}},
            "backends": out}
    rows = [row for row in summary_rows(fake) if row[0].startswith("--backend auto")]
    assert len(rows) == 2 and rows[0][1].startswith("onnxruntime: ")


def test_the_reproduce_row_is_the_wall_time_of_the_last_whole_run_from_an_empty_directory(tmp_path):
    """Stages run side by side, so the stage seconds overstate the wall time; a rerun or an --only run is no
    measurement of the whole study."""
    from motioncomp.bench.run import reproduce_timings
    from motioncomp.bench.summary import summary_rows

    (tmp_path / "results.json").write_text(json.dumps({"meta": {"preset": "quick", "timings": {}, "total_s": 1200.0}}))
    assert "wall_s" not in reproduce_timings(tmp_path / "results.json")
    runs = [{"preset": "quick", "whole": True, "reused": 0, "ran": 220, "wall_s": 800.0},
            {"preset": "quick", "whole": True, "reused": 0, "ran": 220, "wall_s": 650.0},
            {"preset": "quick", "whole": True, "reused": 220, "ran": 0, "wall_s": 3.0},
            {"preset": "quick", "whole": False, "reused": 0, "ran": 30, "wall_s": 100.0}]
    (tmp_path / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in runs))
    rep = reproduce_timings(tmp_path / "results.json")
    assert rep["wall_s"] == 650.0 and rep["total_s"] == 1200.0
    fake = {"peak": {"gflops": 1.0, "threads": 1}, "fk": {"points_configs_per_s": 1.0}, "generate": {"median_s": 1.0},
            "mmd": {"mmd_fk_median_s": 1.0}, "training_cpu": {"samples_per_s": 1.0, "train_gflops": 1.0,
                                                              "fraction_of_peak": 0.5, "projected_train_s": 1.0},
            "eval_cost": {"N2_models_ratio": 1.0, "N3_models_ratio": 1.0}, "sampling": {"trajectories_per_s": {}},
            "reproduce": rep}
    row = [r for r in summary_rows(fake) if r[0].startswith("reproduce")][0]
    assert row[1:] == ("10.8 min (20.0 min of stage time)", "<= 15 min (quick)", "yes")
