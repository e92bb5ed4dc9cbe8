"""The benchmark plumbing: BENCHMARKS.md keeps earlier runs, timings are medians, the matmul peak is sane."""

import itertools

import pytest

from motioncomp.bench.common import matmul_peak_gflops, median_time
from motioncomp.bench.markdown import HEADER, prepend_section, render_rows


def test_prepend_keeps_earlier_sections_newest_first(tmp_path):
    path = tmp_path / "BENCHMARKS.md"
    prepend_section(path, "## run one\n\nfirst")
    prepend_section(path, "## run two\n\n" + render_rows([("fk", "900k/s", ">= 200k/s", "yes")]))
    text = path.read_text()
    assert text.startswith(HEADER)
    assert text.count(HEADER) == 1
    assert text.index("## run two") < text.index("## run one")
    assert "| fk | 900k/s | >= 200k/s | yes |" in text and "first" in text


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
    from motioncomp.bench.run import _composed_rows
    from motioncomp.bench.sampling import random_policies
    from motioncomp.diffusion.representation import DEFAULT_COEFFS

    new, old = random_policies(1, "tiny", kind="bspline")[0], random_policies(1, "tiny")[0]
    assert new.event_shape == (DEFAULT_COEFFS, 7) and old.event_shape == (64, 7)
    rows = _composed_rows({"representation": "bspline", "rows": 12, "median_s": 9.0, "bf16_median_s": 3.0},
                          lambda b: "yes" if b else "no")
    assert [r[0] for r in rows] == ["250 composed trajectories, 2 policies (bspline, 12 rows), ddpm-100, fp32",
                                    "250 composed trajectories, 2 policies (bspline, 12 rows), ddpm-100, bf16 networks"]
    assert [r[3] for r in rows] == ["no", "yes"]
