"""``--precision auto``: bf16 only where native and measured faster (motioncomp.runtime.precision), probes forced."""

from __future__ import annotations

import pytest
import torch

from motioncomp.runtime import precision as pr
from motioncomp.runtime.errors import MotioncompError


def _force(monkeypatch, native: bool, slowdown: float | None):
    """Make the capability probe report ``native`` and the micro-benchmark measure ``slowdown`` (None: must not run)."""
    monkeypatch.setattr(pr, "native_bf16", lambda device: native)

    def bench(device):
        if slowdown is None:
            raise AssertionError("the benchmark ran although the answer was already known")
        return slowdown

    monkeypatch.setattr(pr, "bf16_slowdown", bench)


def test_auto_without_native_bf16_is_fp32_without_benchmarking(monkeypatch, capsys):
    _force(monkeypatch, native=False, slowdown=None)
    assert pr.resolve_precision("auto", "cpu") == "fp32"
    assert capsys.readouterr().err == ""


def test_explicit_bf16_without_native_bf16_is_honoured_with_a_warning_naming_the_ratio(monkeypatch, capsys):
    _force(monkeypatch, native=False, slowdown=5.5)
    assert pr.resolve_precision("bf16", "cpu") == "bf16"
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "without native bf16" in err and "5.5x the fp32 time" in err
    assert pr.cpu_capability() in err


@pytest.mark.parametrize("slowdown, expected", [(0.5, "bf16"), (1 / pr.MIN_SPEEDUP, "bf16"), (0.9, "fp32"),
                                                (1.3, "fp32")])
def test_auto_with_native_bf16_follows_the_benchmark(monkeypatch, capsys, slowdown, expected):
    _force(monkeypatch, native=True, slowdown=slowdown)
    assert pr.resolve_precision("auto", "cpu") == expected
    assert pr.resolve_precision("bf16", "cpu") == "bf16"
    assert capsys.readouterr().err == ""  # native: an explicit bf16 is not warned about


def test_fp32_is_fp32_and_unknown_names_are_one_line_errors(monkeypatch):
    _force(monkeypatch, native=True, slowdown=None)
    assert pr.resolve_precision("fp32", "cpu") == "fp32"
    with pytest.raises(MotioncompError, match="unknown precision 'fp16'"):
        pr.resolve_precision("fp16", "cpu")


@pytest.mark.parametrize("line, native", [
    ("flags\t\t: fpu sse avx2 fma avx512f avx512bw avx512_bf16\n", True),
    ("flags\t\t: fpu sse avx2 fma amx_tile amx_bf16\n", True),
    ("Features\t: fp asimd bf16 i8mm\n", True),
    ("flags\t\t: fpu sse avx2 fma avx512f avx512bw\n", False),  # AVX-512 alone is not bf16
    ("flags\t\t: fpu sse avx2 fma\n", False),
])
def test_cpu_flags_decide_native_bf16(monkeypatch, tmp_path, line, native):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t: Some CPU\n" + line)
    real = pr.cpu_flags
    monkeypatch.setattr(pr, "cpu_flags", lambda path=str(info): real(path))
    assert pr.native_bf16(torch.device("cpu")) is native
    assert pr.cpu_flags(str(tmp_path / "missing")) == set()


def test_the_benchmark_measures_a_ratio_once_per_device():
    pr.bf16_slowdown.cache_clear()
    r = pr.bf16_slowdown("cpu")
    assert r > 0 and pr.bf16_slowdown("cpu") == r and pr.bf16_slowdown.cache_info().hits == 1


def test_the_study_records_bf16_in_its_sample_configs_and_leaves_fp32_keys_alone(monkeypatch, tmp_path):
    from motioncomp.study.cache import Pipeline
    from motioncomp.study.plan import Study
    from motioncomp.study.presets import get_preset

    def plan(native: bool, slowdown: float, precision: str = "auto"):
        _force(monkeypatch, native=native, slowdown=slowdown)
        pipeline = Pipeline(tmp_path, progress=False)
        key = Study(pipeline, get_preset("smoke"), "cpu", precision).samples("x", ["reach+x"], [1.0], "blend", "ddpm")
        return pipeline.stages[key].config, pipeline.hash(key)

    fp32_cfg, fp32_hash = plan(native=True, slowdown=1.0, precision="fp32")  # what every run before auto planned
    auto_cfg, auto_hash = plan(native=False, slowdown=5.0)
    assert "precision" not in auto_cfg and auto_hash == fp32_hash
    bf16_cfg, bf16_hash = plan(native=True, slowdown=0.5)
    assert bf16_cfg["precision"] == "bf16" and bf16_hash != fp32_hash
