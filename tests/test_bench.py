"""The benchmark plumbing: BENCHMARKS.md keeps earlier runs, timings are medians, the matmul peak is sane."""

import itertools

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
