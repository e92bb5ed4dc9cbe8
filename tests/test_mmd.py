"""MMD-FK, its baselines, the bootstrap CI and the paired/independent protocol check."""

import numpy as np
import pytest

from motioncomp.metrics import (bootstrap_from_grams, fk_points, mmd_bootstrap, mmd_config, mmd_ee, mmd_fk,
                                mmd_fk_points, shares_initial_states)
from motioncomp.metrics.mmd import grams, kernel_gram, mmd_from_grams, points_to_features
from motioncomp.robot.fr3 import home_qpos, joint_limits
from motioncomp.robot.kinematics import default_fk
from motioncomp.runtime.errors import MotioncompError
from stats import mean_tolerance

STATES = 17  # short trajectories keep the tests fast


def paths(seed, n, shift=0.0, states=STATES):
    """Smooth random joint paths from near home (a distribution indexed by ``shift``)."""
    rng = np.random.default_rng(seed)
    lo, hi = joint_limits()
    s = np.linspace(0, 1, states)[None, :, None]
    q0 = home_qpos() + rng.normal(0, 0.15, (n, 1, 7))
    return np.clip(q0 + (10 * s**3 - 15 * s**4 + 6 * s**5) * rng.normal(0, 0.3, (n, 1, 7)) + shift, lo, hi)


def naive_mmd(X, Y, gamma, feats):
    """Eq. 11 by explicit double loops over pairs and control points."""
    def k(a, b):
        return np.mean([(1 + gamma / 2 * np.sum((a[m] - b[m]) ** 2)) ** -2 for m in range(len(a))])

    FX, FY = [feats(x) for x in X], [feats(y) for y in Y]
    m, n = len(FX), len(FY)
    xx = sum(k(FX[i], FX[j]) for i in range(m) for j in range(m) if i != j) / (m * (m - 1))
    yy = sum(k(FY[i], FY[j]) for i in range(n) for j in range(n) if i != j) / (n * (n - 1))
    xy = sum(k(FX[i], FY[j]) for i in range(m) for j in range(n)) / (m * n)
    return xx + yy - 2 * xy


def test_matches_naive_double_loop():
    fk = default_fk()
    X, Y = paths(0, 6), paths(1, 5, shift=0.1)
    per_point = lambda x: [fk.points(x)[:, m] for m in range(len(fk.control_point_names))]  # noqa: E731
    for gamma in (0.5, 3.0):
        assert abs(mmd_fk(X, Y, gamma) - naive_mmd(X, Y, gamma, per_point)) < 1e-10
        assert abs(mmd_ee(X, Y, gamma) - naive_mmd(X, Y, gamma, lambda x: [fk.ee(x)])) < 1e-10
        assert abs(mmd_config(X, Y, gamma) - naive_mmd(X, Y, gamma, lambda x: [x])) < 1e-10
    sub = ["fr3_link4", "attachment_site"]
    pick = lambda x: [fk.points(x)[:, 1], fk.points(x)[:, 4]]  # noqa: E731
    assert abs(mmd_fk(X, Y, 1.0, control_points=sub) - naive_mmd(X, Y, 1.0, pick)) < 1e-10


def test_precomputed_points_and_symmetry():
    X, Y = paths(2, 30), paths(3, 25, shift=0.1)
    v = mmd_fk(X, Y)
    assert mmd_fk_points(fk_points(X), fk_points(Y)) == pytest.approx(v, abs=1e-14)
    assert mmd_fk(Y, X) == pytest.approx(v, abs=1e-12)
    assert mmd_config(X, Y) == pytest.approx(mmd_config(Y, X), abs=1e-12)
    assert mmd_fk(X, Y) == v  # deterministic


def null_se(X, Y, perms: int = 200) -> float:
    """SD of MMD-FK over random splits of X ∪ Y into sets of their sizes: the estimator's standard error when both
    sets come from one distribution (a permutation estimate)."""
    F = points_to_features(fk_points(np.concatenate([X, Y])))
    K, rng, values = kernel_gram(F, F), np.random.default_rng(0), []
    for _ in range(perms):
        i = rng.permutation(len(F))
        a, b = i[:len(X)], i[len(X):]
        values.append(mmd_from_grams(K[np.ix_(a, a)], K[np.ix_(b, b)], K[np.ix_(a, b)]))
    return float(np.std(values))


def test_two_samples_of_one_distribution_are_close_and_a_shift_grows():
    X = paths(4, 80)
    se = null_se(X, paths(5, 80))  # ~0.004 at 80 vs 80 (0.0042 over 100 seeds)
    null = [mmd_fk(X, paths(seed, 80)) for seed in (5, 6, 7)]
    assert max(abs(v) for v in null) < 4 * se  # 4 SE
    assert mmd_fk(X, paths(5, 80, shift=0.2)) > 4 * se  # a 0.2 rad shift: 0.12 ± 0.02, outside the null band
    # each step adds >= 5.7 SD of its increment (100 seeds; 0 -> 0.05 rad did not: 1.3 SD, 8% of seeds decrease)
    shifts = [0.0, 0.2, 0.4, 0.8]
    for f in (mmd_fk, mmd_ee, mmd_config):
        values = [f(X, paths(5, 80, shift=s)) for s in shifts]
        assert np.all(np.diff(values) > 0), (f.__name__, values)


def test_bad_inputs_are_one_line_errors():
    X = paths(8, 5)
    cases = [
        (X[:1], X, "at least 2"),
        (X, X[:, :-1], "shapes differ"),
        (X, X[..., :6], "shapes differ"),
        (X[..., :6], X[..., :6], "7 joints"),
        (X[0], X[0], "dimensions"),
    ]
    for A, B, msg in cases:
        with pytest.raises(MotioncompError, match=msg):
            mmd_fk(A, B)
    bad = X.copy()
    bad[2, 3, 1] = np.nan
    for f in (mmd_fk, mmd_ee, mmd_config):
        with pytest.raises(MotioncompError, match="NaN"):
            f(X, bad)
    with pytest.raises(MotioncompError, match="at least 2"):
        mmd_config(X, X[:1])
    with pytest.raises(MotioncompError, match="unknown control point"):
        mmd_fk(X, X, control_points=["fr3_link0"])
    with pytest.raises(MotioncompError, match="gamma"):
        mmd_fk(X, X, gamma=0.0)
    with pytest.raises(MotioncompError, match="xyz"):
        mmd_fk_points(np.zeros((3, 4, 2, 2)), np.zeros((3, 4, 2, 2)))


def test_bootstrap_interval_and_duplicate_handling():
    X, Y = paths(9, 40), paths(10, 40, shift=0.05)
    r = mmd_bootstrap(X, Y, n_boot=400, seed=0)
    assert r["value"] == pytest.approx(mmd_fk(X, Y), abs=1e-12)
    assert r["low"] <= r["value"] <= r["high"] and r["n_boot"] == 400
    reps = r["replicates"]
    # Pairs of the same original trajectory are left out, so replicates centre on the value;
    # excluding only the resampled diagonal would shift them up by ~2 standard deviations here.
    assert abs(reps.mean() - r["value"]) < mean_tolerance(reps.std(), len(reps), k=5)  # 5 SE of the replicates' mean
    again = mmd_bootstrap(X, Y, n_boot=400, seed=0)
    assert again["low"] == r["low"] and again["high"] == r["high"]
    assert mmd_bootstrap(X, Y, n_boot=400, seed=1)["low"] != r["low"]
    narrow = mmd_bootstrap(X, Y, n_boot=400, seed=0, level=0.5)
    assert r["low"] < narrow["low"] < narrow["high"] < r["high"]
    assert mmd_bootstrap(X, Y, n_boot=50, space="config")["value"] == pytest.approx(mmd_config(X, Y), abs=1e-12)
    assert mmd_bootstrap(X, Y, n_boot=50, space="ee")["value"] == pytest.approx(mmd_ee(X, Y), abs=1e-12)


def test_bootstrap_replicate_equals_explicit_resample():
    X, Y = paths(11, 7), paths(12, 6)
    G = grams(points_to_features(fk_points(X)), points_to_features(fk_points(Y)), 1.0)
    rep = bootstrap_from_grams(*G, n_boot=1, seed=3)["replicates"][0]
    rng = np.random.default_rng(3)  # the same draws, in the same order, as the implementation
    ix, iy = rng.integers(0, 7, (1, 7))[0], rng.integers(0, 6, (1, 6))[0]

    def within(K, idx):
        vals = [K[a, b] for a in idx for b in idx if a != b]  # a != b as ORIGINAL indices
        return sum(vals) / len(vals)

    expect = within(G[0], ix) + within(G[1], iy) - 2 * np.mean(G[2][np.ix_(ix, iy)])
    assert rep == pytest.approx(expect, abs=1e-12)
    with pytest.raises(MotioncompError, match="level"):
        bootstrap_from_grams(*G, level=1.0)
    with pytest.raises(MotioncompError, match="n_boot"):
        bootstrap_from_grams(*G, n_boot=0)


def test_shares_initial_states():
    X = paths(13, 6)
    Y = paths(14, 6)
    Y[:, 0] = X[::-1, 0]  # same starts, other order, other motions
    assert shares_initial_states(X, Y)
    assert not shares_initial_states(X, paths(15, 6))
    assert not shares_initial_states(X, Y[:5])
    Z = Y.copy()
    Z[:, 0] += 1e-12
    assert shares_initial_states(X, Z)
    Z[0, 0, 3] += 1e-6
    assert not shares_initial_states(X, Z)
    A, B = X[[0, 0, 1, 3, 4, 5]], X[[0, 1, 1, 3, 4, 5]]  # same set of starts, other multiplicities
    assert not shares_initial_states(A, B)
    assert shares_initial_states(A, A[[1, 0, 2, 3, 4, 5]])
