"""The paired bootstrap of several methods on one ground truth, the paired end-point error, and the few-shot
verdicts built on them (reproduced / did not reproduce / inconclusive)."""

import numpy as np
import pytest
from stats import mean_tolerance

from motioncomp.metrics.mmd import grams, mmd_from_grams
from motioncomp.metrics.paired import interval, paired_endpoint_error, paired_replicates, reduction
from motioncomp.runtime.errors import MotioncompError
from motioncomp.study.experiments.fewshot_verdict import verdict

BIAS = 0.002


def _paired(n=60, shift=0.0, seed=0):
    # One point per "state": truth g_i = s_i + noise, a method x_i = s_i + shift + noise; (n, 1, 2) features.
    rng = np.random.default_rng(seed)
    s = rng.normal(0.0, 1.0, (n, 1, 2))
    return s + 0.3 * rng.normal(size=s.shape), s + shift + 0.3 * rng.normal(size=s.shape)


def test_values_are_the_full_sample_mmd_and_the_replicates_centre_on_them():
    truth, near = _paired()
    _, far = _paired(shift=0.5)
    reps = paired_replicates({"truth": truth, "near": near, "far": far}, "truth", gamma=1.0, n_boot=2000, seed=1)
    assert set(reps) == {"near", "far"}
    for name, x in (("near", near), ("far", far)):
        assert reps[name]["value"] == pytest.approx(mmd_from_grams(*grams(x, truth, 1.0)))
        r = reps[name]["replicates"]
        # Each state's row pair counted once per draw keeps the replicates centred on the value: 4 SE of the
        # replicates' mean plus a bias allowance of 0.002 (the bootstrap's own bias, 0.0001-0.0004 measured on
        # 8 such sets); counting the w^2 duplicate row pairs instead shifted the mean by 0.015-0.024.
        assert abs(r.mean() - reps[name]["value"]) < mean_tolerance(r.std(), r.size) + BIAS
        ci = interval(reps[name]["value"], r)
        assert ci["low"] < ci["value"] < ci["high"]
    assert reps["far"]["value"] > reps["near"]["value"]


def test_shared_state_draws_make_a_set_against_itself_a_zero_reduction_in_every_replicate():
    truth, x = _paired()
    reps = paired_replicates({"truth": truth, "a": x, "b": x.copy()}, "truth", n_boot=50, seed=0)
    np.testing.assert_array_equal(reps["a"]["replicates"], reps["b"]["replicates"])
    r = reduction(reps["a"], reps["b"])
    assert r["value"] == 0.0 and r["low"] == 0.0 and r["high"] == 0.0


def test_unpaired_sets_are_refused():
    truth, x = _paired()
    with pytest.raises(MotioncompError, match="one trajectory per initial state"):
        paired_replicates({"truth": truth, "x": x[:-1]}, "truth")


def test_paired_endpoint_error_is_the_mean_distance_of_the_final_displacements():
    ee = np.zeros((2, 3, 3))
    ee[:, -1] = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0]]
    other = ee.copy()
    other[:, -1] = [[0.1, 0.03, 0.0], [0.0, 0.2, 0.04]]
    assert paired_endpoint_error(ee, other) == pytest.approx(0.035)
    assert paired_endpoint_error(ee, ee) == 0.0


def _entry(value, spread, n=400, seed=0):
    reps = value + spread * np.random.default_rng(seed).standard_normal(n)
    return {"value": value, "replicates": reps}


@pytest.mark.parametrize("method,baseline,word", [
    ((0.02, 0.002), (0.10, 0.005), "reproduced"),  # 80% lower, the reduction's interval far above 30%
    ((0.09, 0.002), (0.10, 0.002), "did not reproduce"),  # 10% lower, the reduction's interval well below 30%
    ((0.05, 0.04), (0.10, 0.04), "inconclusive"),  # 50% lower, but unpaired noise: the interval contains 30%
])
def test_verdicts_follow_the_reductions_interval(method, baseline, word):
    floor = _entry(0.0, 0.0)
    v = verdict(_entry(*method, seed=1), _entry(*baseline, seed=2), floor)
    assert v["verdict"] == word, v
    assert v["reduction"]["value"] == pytest.approx(1 - method[0] / baseline[0])


def _shared(ratio, own, n=400):
    """A method at ``ratio`` times the baseline in every replicate (the states' noise shared), plus its own noise."""
    rng = np.random.default_rng(4)
    base = 0.10 + 0.03 * rng.standard_normal(n)
    method = ratio * base + own * rng.standard_normal(n)
    return {"value": ratio * 0.10, "replicates": method}, {"value": 0.10, "replicates": base}


@pytest.mark.parametrize("ratio,own,word", [
    (0.5, 0.002, "reproduced"),  # T3 k = 5, (d) vs (a'): 50% [39%, 59%]; the two own intervals overlap widely
    (0.7, 0.002, "inconclusive"),  # a reduction of 30%: its interval contains the threshold
    (0.6, 0.02, "inconclusive"),  # 40%, but the method's own noise widens the interval below 30%
    (0.9, 0.002, "did not reproduce"),  # 10%, the whole interval below 30%
])
def test_a_paired_reduction_decides_though_the_two_own_intervals_overlap(ratio, own, word):
    method, baseline = _shared(ratio, own)
    v = verdict(method, baseline, _entry(0.0, 0.0))
    assert v["verdict"] == word, v
    r, em, eb = v["reduction"], v["method_excess"], v["baseline_excess"]
    assert em["high"] > eb["low"]  # the unpaired view: the excess intervals overlap in every case
    assert (r["low"] > 0.3) == (word == "reproduced") and (r["high"] < 0.3) == (word == "did not reproduce")


def test_the_verdict_measures_excess_over_the_floor():
    # 0.01 and 0.02 above a floor of 0.05: the excess halves (reduction 0.5), though 0.06 is only 14% below 0.07.
    floor = _entry(0.05, 0.001, seed=3)
    v = verdict({"value": 0.06, "replicates": floor["replicates"] + 0.01},
                {"value": 0.07, "replicates": floor["replicates"] + 0.02}, floor)
    assert v["reduction"]["value"] == pytest.approx(0.5) and v["method_excess"]["value"] == pytest.approx(0.01)
    assert v["verdict"] == "reproduced"
