"""Demonstration quality: chatter detector, the primitive-derived jerk bound on every primitive, rejection reasons."""

import time

import numpy as np
import pytest

from motioncomp.data.generate import generate_demonstrations
from motioncomp.data.primitives import primitive_names
from motioncomp.data.quality import chatter, jerk_bound, jerk_norms, rejection_reason
from motioncomp.metrics import trajectory_jerk
from motioncomp.data.spec import parse_spec
from motioncomp.robot import workspace
from motioncomp.robot.jacobian import SiteJacobian

PER_PRIMITIVE = 10  # x 30 primitives = 300 random initial states
HORIZON = 64  # the default; at 32 the fastest circles saturate the velocity bound (see docs)


def test_jerk_norms_and_trajectory_jerk_on_a_cubic():
    t = np.arange(10.0)
    q = np.stack([t**3, -2 * t**3], axis=1)  # third difference 6 and -12 at every step
    np.testing.assert_allclose(jerk_norms(q), np.full(7, np.hypot(6, 12)))
    assert trajectory_jerk(q[None]).mean() == pytest.approx(9.0)


def test_chatter_flags_alternating_steps_and_passes_smooth_oscillation():
    s = np.linspace(0, 1, 65)
    smooth = np.outer(0.05 * np.sin(2 * np.pi * 6 * s), np.ones(7))  # 6 cycles, steps up to 0.03 rad: smooth
    bad = smooth.copy()
    bad[-7:, 3] += 0.05 * (-1.0) ** np.arange(7)  # the chatter pattern: joint 4 flips on every step
    assert not chatter(smooth) and chatter(bad)
    assert chatter(np.stack([smooth, bad])).tolist() == [False, True]
    tiny = smooth.copy()
    tiny[-7:, 3] += 5e-4 * (-1.0) ** np.arange(7)  # below the amplitude: numerical noise, not chatter
    assert not chatter(tiny)


def _targets(ts, spec, i):
    s = np.arange(ts.q.shape[1]) / (ts.q.shape[1] - 1)
    return ts.ee[i, 0] + spec.displacement(s, ts.label[i], ts.params[i])


@pytest.mark.slow
def test_every_demo_of_every_primitive_respects_the_primitive_jerk_bound():
    # the generator redraws a demo that breaks the bound, so the IK itself must never need that:
    # no draw that tracked its target was rejected for chatter or the bound
    jac = SiteJacobian()
    start, worst, n = time.perf_counter(), 0.0, 0
    for k, name in enumerate(primitive_names()):
        ts = generate_demonstrations(name, PER_PRIMITIVE, seed=100 + k, horizon=HORIZON, progress=False)
        why = ts.meta["rejections"]["per_reason"]
        assert why["jerk_bound"] == 0 and why["ik_chatter"] == 0, (name, why)
        spec = parse_spec(name)
        for i in range(len(ts)):
            ratio = jerk_norms(ts.q[i]) / jerk_bound(ts.q[i], _targets(ts, spec, i), jac)
            worst = max(worst, float(ratio.max()))
            n += 1
    assert n == len(primitive_names()) * PER_PRIMITIVE == 300
    assert worst <= 1.0, f"a demonstration breaks its jerk bound by {worst:.2f}x"
    assert time.perf_counter() - start < 120


def test_bound_rejects_chatter_added_to_a_clean_demo():
    jac = SiteJacobian()
    spec = parse_spec("reach+x")
    ts = generate_demonstrations(spec, 1, seed=3, progress=False)
    q, x = ts.q[0], _targets(ts, spec, 0)
    assert rejection_reason(q, x, jac) is None
    assert np.all(jerk_norms(q) <= jerk_bound(q, x, jac))
    kicked = q.copy()
    kicked[40, 3] += 0.01  # one 10 mrad kick: jerk 30 mrad around step 40
    assert np.any(jerk_norms(kicked) > jerk_bound(kicked, x, jac))
    assert rejection_reason(kicked, x, jac) == "jerk_bound"
    flipping = q.copy()
    flipping[-7:, 3] += 0.05 * (-1.0) ** np.arange(7)
    assert rejection_reason(flipping, x, jac) == "ik_chatter"


def test_generate_counts_rejections_by_reason():
    # seed-0 reach+x demo 8 reaches a singularity (it chattered before the damping); it is redrawn
    ts = generate_demonstrations("reach+x", 9, seed=0, progress=False)
    rej = ts.meta["rejections"]
    assert set(rej["per_reason"]) == {"tracking_error", "joint_limits", "near_singular", "ik_chatter", "jerk_bound",
                                      "singular_band"}
    assert sum(rej["per_reason"].values()) == rej["count"]
    assert rej["per_reason"]["near_singular"] == 1
    assert not chatter(ts.q).any()


def test_a_draw_that_enters_the_damping_band_is_redrawn_from_a_new_start():
    # seed-0 reach+x demo 173's first draw passes every other check but comes to sigma 0.012 (band: < 0.03), where the
    # damping kinked its path (docs/demo-quality.md); it is redrawn, from the same per-demo generator
    from motioncomp.data.generate import make_demo
    from motioncomp.robot.ik import DiffIK

    ik, spec = DiffIK(), parse_spec("reach+x")
    seq = np.random.SeedSequence(0).spawn(174)[173]
    demo = make_demo(spec, np.random.default_rng(seq), ik, 64)
    assert demo.reasons == ("singular_band",) and demo.min_sigma >= ik.config.singular_threshold
    again = make_demo(spec, np.random.default_rng(seq), ik, 64)
    np.testing.assert_array_equal(demo.q, again.q)  # deterministic from the seed
    first = np.random.default_rng(seq)
    spec.sample_label(first)
    assert not np.allclose(demo.q[0], workspace.random_initial_state(first, ik))  # a new initial state


def test_no_generated_demo_enters_the_band_and_meta_counts_the_redraws():
    from motioncomp.robot.ik import IKConfig

    # a band wider than the default (sigma < 0.15: the median demo's smallest sigma is ~0.14) forces redraws
    config = IKConfig(singular_threshold=0.15, singular_damping=0.15**2)
    ts = generate_demonstrations("reach+x|reach+y", 6, seed=5, progress=False, ik_config=config)
    band, rej = ts.meta["singular_band"], ts.meta["rejections"]
    assert band["threshold"] == 0.15 and band["redrawn"] == rej["per_reason"]["singular_band"] > 0
    assert sum(rej["per_reason"].values()) == rej["count"]
    jac = SiteJacobian()
    sigma = min(jac.terms(q).sigma.min() for q in ts.q)
    assert sigma >= band["min_sigma"] >= 0.15
    again = generate_demonstrations("reach+x|reach+y", 6, seed=5, progress=False, ik_config=config, workers=2)
    np.testing.assert_array_equal(ts.q, again.q)
    assert again.meta["singular_band"] == band
    default = generate_demonstrations("reach+x", 8, seed=0, progress=False)  # the default band, 0.03
    assert default.meta["singular_band"]["min_sigma"] >= 0.03 and default.meta["singular_band"]["redrawn"] == 0
