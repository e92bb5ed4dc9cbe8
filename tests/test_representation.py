"""Trajectory representations: delta_q and the B-spline / sine bases, encode/decode, bounds, configs."""

import numpy as np
import pytest
import torch

from motioncomp.diffusion.bases import DEGREE, bspline_basis, clamped_knots, design_matrix, sine_basis
from motioncomp.diffusion.representation import DEFAULT_COEFFS, Representation, parse_kind
from motioncomp.robot.fr3 import home_qpos, joint_limits
from motioncomp.runtime.errors import MotioncompError

L = 64


def smooth_moves(n=6, horizon=L, seed=0) -> np.ndarray:
    """Minimum-jerk joint moves of up to ~0.5 rad from random starts near home, (n, L+1, 7)."""
    rng = np.random.default_rng(seed)
    q0 = home_qpos() + 0.1 * rng.standard_normal((n, 7))
    s = np.linspace(0, 1, horizon + 1)[None, :, None]
    return q0[:, None] + 0.3 * rng.standard_normal((n, 1, 7)) * (10 * s**3 - 15 * s**4 + 6 * s**5)


def bspline(coeffs=DEFAULT_COEFFS, horizon=L) -> Representation:
    return Representation.for_robot(kind=f"bspline:{coeffs}", horizon=horizon)


def test_bspline_basis_is_a_clamped_partition_of_unity():
    B = bspline_basis(L, 16)
    assert B.shape == (L + 1, 16)
    assert np.all(B[0] == 0) and B.min() >= 0
    np.testing.assert_allclose(B[1:].sum(axis=1) + _pinned_weight(L, 16)[1:], 1.0, atol=1e-12)
    np.testing.assert_allclose(B[-1], np.eye(16)[-1], atol=1e-12)  # ends at the last control point
    assert np.linalg.matrix_rank(B[1:]) == 16
    knots = clamped_knots(17)
    assert len(knots) == 17 + 4 and np.all(knots[:4] == 0) and np.all(knots[-4:] == 1)


def _pinned_weight(horizon, k):
    from scipy.interpolate import BSpline

    return BSpline.design_matrix(np.arange(horizon + 1) / horizon, clamped_knots(k + 1), 3).toarray()[:, 0]


def test_the_design_matrix_is_scipys_bit_for_bit():
    """bases computes the B-spline itself (no scipy.interpolate import); it must be scipy's matrix exactly."""
    from scipy.interpolate import BSpline

    for horizon in (3, 16, 24, 63, 64, 100, 128):
        s = np.arange(horizon + 1) / horizon
        for k in range(DEGREE, min(horizon, 40) + 1):
            knots = clamped_knots(k + 1)
            assert np.array_equal(design_matrix(s, knots), BSpline.design_matrix(s, knots, DEGREE).toarray()), (horizon, k)
    s = np.random.default_rng(0).uniform(0, 1, 500)  # off the grid too, knots uneven
    knots = np.concatenate([np.zeros(4), np.sort(np.random.default_rng(1).uniform(0, 1, 9)), np.ones(4)])
    assert np.array_equal(design_matrix(s, knots), BSpline.design_matrix(s, knots, DEGREE).toarray())


def test_sine_basis_vanishes_at_the_start_only():
    S = sine_basis(L, 8)
    assert np.all(S[0] == 0) and np.all(np.abs(S[-1]) > 0.99)


@pytest.mark.parametrize("kind", ["delta_q", "bspline:16", "sine:16"])
def test_first_state_is_q0_exactly_and_decode_is_linear(kind):
    rep = Representation.for_robot(kind=kind, horizon=L)
    rows = rep.rows(L)
    rng = np.random.default_rng(1)
    x, y = rng.standard_normal((2, 3, rows, 7))
    q0 = home_qpos() + 0.1 * rng.standard_normal((3, 7))
    qx = rep.decode(x, q0)
    assert qx.shape == (3, L + 1, 7) and np.array_equal(qx[:, 0], q0)
    zero = rep.decode(np.zeros_like(x), q0)
    np.testing.assert_allclose(rep.decode(2.0 * x - 0.5 * y, q0) - zero,
                               2.0 * (qx - zero) - 0.5 * (rep.decode(y, q0) - zero), atol=1e-12)
    np.testing.assert_allclose(zero, np.repeat(q0[:, None], L + 1, axis=1), atol=1e-15)
    qt = rep.decode(torch.from_numpy(x), torch.from_numpy(q0))
    assert isinstance(qt, torch.Tensor) and torch.allclose(qt, torch.from_numpy(qx), atol=1e-12)


def test_bspline_round_trip_on_smooth_moves_and_on_its_own_curves():
    rep = bspline()
    q = smooth_moves()
    x = rep.encode(q)
    assert x.shape == (6, DEFAULT_COEFFS, 7)
    back = rep.decode(x, q[:, 0])
    assert np.sqrt(np.mean((back - q) ** 2)) < 1e-4 and np.abs(back[:, -1] - q[:, -1]).max() < 1e-4
    np.testing.assert_allclose(rep.encode(back), x, atol=1e-10)  # exact on curves it can represent
    xt = rep.encode(torch.from_numpy(q))
    assert isinstance(xt, torch.Tensor) and torch.allclose(xt, torch.from_numpy(x), atol=1e-10)
    with pytest.raises(MotioncompError, match="horizon 64, not 32"):
        rep.encode(q[:, :33])
    with pytest.raises(MotioncompError, match="shape"):
        rep.decode(x[:, :8], q[:, 0])


@pytest.mark.parametrize("kind", ["delta_q", "bspline:16"])
def test_bounds_keep_decoded_trajectories_inside_the_joint_box(kind):
    rep = Representation.for_robot(kind=kind, horizon=L)
    lo, hi = joint_limits()
    rng = np.random.default_rng(2)
    q0 = home_qpos() + 0.2 * rng.standard_normal((50, 7))
    x = 8.0 * rng.standard_normal((50, rep.rows(L), 7))  # far outside the box
    blo, bhi = rep.bounds(q0, lo, hi)
    assert blo.shape == bhi.shape == (50, 1, 7)
    q_raw = rep.decode(x, q0)
    assert ((q_raw < lo) | (q_raw > hi)).any()
    q = rep.decode(np.clip(x, blo, bhi), q0)
    assert np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12)
    if kind == "delta_q":  # exact: the bounds are the box itself
        at_upper = rep.decode(np.broadcast_to(bhi, x.shape), q0)[:, 1:]
        np.testing.assert_allclose(at_upper, np.broadcast_to(hi, (50, L, 7)))
    tlo, thi = rep.bounds(torch.from_numpy(q0), lo, hi)
    assert isinstance(tlo, torch.Tensor) and torch.allclose(thi, torch.from_numpy(bhi))


def test_sine_has_no_box_bounds():
    with pytest.raises(MotioncompError, match="no per-coefficient joint bounds"):
        Representation.for_robot(kind="sine:8", horizon=L).bounds(home_qpos()[None], *joint_limits())


def test_configs_round_trip_and_old_configs_load_as_delta_q():
    old = {"kind": "delta_q", "scale": 0.25, "clip_range": 8.0, "obs_center": list(map(float, home_qpos())),
           "obs_scale": 0.25}
    rep = Representation.from_dict(old)
    assert rep.kind == "delta_q" and rep.to_dict() == old and rep == Representation.for_robot()
    new = bspline(12).to_dict()
    assert new["kind"] == "bspline" and new["horizon"] == L and new["coeffs"] == 12
    assert Representation.from_dict(new) == bspline(12)
    assert parse_kind("bspline") == ("bspline", DEFAULT_COEFFS) and parse_kind("delta_q") == ("delta_q", 0)
    # old checkpoints decode bit for bit as before: q0, then q0 + x * scale
    rng = np.random.default_rng(3)
    x, q0 = rng.standard_normal((2, 8, 7)), rng.standard_normal((2, 7))
    assert np.array_equal(rep.decode(x, q0), np.concatenate([q0[:, None], q0[:, None] + x * 0.25], axis=1))
    xt, q0t = torch.from_numpy(x).float(), torch.from_numpy(q0).float()
    assert torch.equal(rep.decode(xt, q0t), torch.cat([q0t[:, None], q0t[:, None] + xt * 0.25], dim=1))


@pytest.mark.parametrize("bad, match", [
    (dict(kind="dct"), "unknown representation"),
    (dict(kind="delta_q:4"), "unknown representation"),
    (dict(kind="bspline:x"), "must be an integer"),
    (dict(kind="bspline:2"), "coefficients"),
    (dict(kind="bspline:70"), "coefficients"),
])
def test_bad_kinds_are_one_line_errors(bad, match):
    with pytest.raises(MotioncompError, match=match):
        Representation.for_robot(horizon=L, **bad)


def test_training_records_the_representation_and_sampling_decodes_full_trajectories(tmp_path):
    from motioncomp.diffusion.checkpoint import load_policy, read_config
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.sampling.rollout import sample_policy
    from motioncomp.trajectories import TrajectorySet, save_trajectories

    q = smooth_moves(n=12, horizon=16)
    ts = TrajectorySet(q=q, ee=np.zeros(q.shape[:2] + (3,)), meta={"robot": "franka_fr3"})
    save_trajectories(tmp_path / "data", ts)
    for kind, rows in (("delta_q", 16), ("bspline:8", 8)):
        run = tmp_path / kind.replace(":", "_")
        train_policy(tmp_path / "data", run, TrainConfig(preset="tiny", steps=2, batch_size=4, threads=1,
                                                         representation=kind), progress=False)
        cfg = read_config(run)
        assert cfg["model"]["horizon"] == rows and cfg["horizon"] == 16
        assert ("coeffs" in cfg["representation"]) == (kind != "delta_q")
        policy = load_policy(run)
        assert policy.event_shape == (rows, 7) and policy.signature["horizon"] == 16
        ts = sample_policy(policy, q[:3, 0], steps=None, seed=0)
        assert ts.q.shape == (3, 17, 7) and np.array_equal(ts.q[:, 0], q[:3, 0])


@pytest.mark.parametrize("spec", ["delta_q", "bspline:12", "bspline:16", "sine:8"])
def test_kind_spec_inverts_parse_kind(spec):
    from motioncomp.diffusion.representation import kind_spec

    assert kind_spec(*parse_kind(spec)) == spec
    assert parse_kind(kind_spec("bspline", DEFAULT_COEFFS)) == parse_kind("bspline")
