"""Primitive displacements and the spec grammar, analytically (no IK)."""

import numpy as np
import pytest

from motioncomp.data.primitives import get_primitive, min_jerk, primitive_names
from motioncomp.data.spec import parse_spec
from motioncomp.runtime.errors import MotioncompError
from stats import proportion_tolerance

S = np.linspace(0.0, 1.0, 2001)
AX = {"x": 0, "y": 1, "z": 2}


def _params_hi(p):
    return np.array([hi for _, hi in p.param_ranges.values()])


def zero_crossings(x, threshold):
    """Sign changes of x, ignoring values within +-threshold (hysteresis)."""
    signs = np.sign(x[np.abs(x) > threshold])
    return int(np.count_nonzero(np.diff(signs)))


@pytest.mark.parametrize("name", primitive_names())
def test_every_primitive_starts_at_zero_with_zero_velocity(name):
    p = get_primitive(name)
    d = p.displacement(S, p.sample_params(np.random.default_rng(0)))
    assert d.shape == (len(S), 3)
    np.testing.assert_allclose(d[0], 0.0, atol=1e-12)
    v = np.gradient(d, S, axis=0)
    assert np.abs(v[0]).max() < 1e-3 and np.abs(v[-1]).max() < 1e-3
    if not name.startswith("reach"):
        np.testing.assert_allclose(d[-1], 0.0, atol=1e-12)  # returns to the start


@pytest.mark.parametrize("name", [n for n in primitive_names() if n.startswith("reach")])
def test_reach_moves_along_its_axis(name):
    p = get_primitive(name)
    sign, axis = (1.0 if name[5] == "+" else -1.0), AX[name[6]]
    dist = 0.2
    d = p.displacement(S, np.array([dist]))
    assert d[-1, axis] == pytest.approx(sign * dist)
    assert np.abs(np.delete(d, axis, axis=1)).max() == 0.0
    assert np.all(np.diff(sign * d[:, axis]) >= 0)  # monotone
    np.testing.assert_allclose(d[:, axis], sign * dist * min_jerk(S))


@pytest.mark.parametrize("name", [n for n in primitive_names() if n.startswith("circle")])
def test_circle_geometry(name):
    p = get_primitive(name)
    plane, toward = name[7:9], name[10:]
    r = 0.08
    d = p.displacement(S, np.array([r]))
    normal = ({0, 1, 2} - {AX[plane[0]], AX[plane[1]]}).pop()
    assert np.abs(d[:, normal]).max() == 0.0
    centre = np.zeros(3)
    centre[AX[toward[1]]] = r if toward[0] == "+" else -r
    np.testing.assert_allclose(np.linalg.norm(d - centre, axis=1), r, atol=1e-12)
    # a full turn: the angle around the centre sweeps 2*pi in the first -> second axis sense
    a, b = d[:, AX[plane[0]]] - centre[AX[plane[0]]], d[:, AX[plane[1]]] - centre[AX[plane[1]]]
    sweep = np.unwrap(np.arctan2(b, a))
    assert sweep[-1] - sweep[0] == pytest.approx(2 * np.pi)
    assert np.all(np.diff(sweep) >= -1e-12)


def test_circle_default_suffix_is_first_axis_positive():
    for plane in ("yz", "xz", "xy"):
        assert get_primitive(f"circle-{plane}").name == f"circle-{plane}@+{plane[0]}"
    with pytest.raises(MotioncompError, match="valid"):
        get_primitive("circle-yz@+x")  # x is not in the yz plane


@pytest.mark.parametrize("family,cycles", [("shake", 3), ("oscillate", 1.5)])
@pytest.mark.parametrize("axis", "xyz")
@pytest.mark.parametrize("sign", "+-")
def test_shake_and_oscillate_amplitude_and_cycles(family, cycles, axis, sign):
    p = get_primitive(f"{family}{sign}{axis}")
    amp = _params_hi(p)[0]
    d = p.displacement(S, np.array([amp]))
    x = d[:, AX[axis]]
    assert np.abs(np.delete(d, AX[axis], axis=1)).max() == 0.0
    assert np.abs(x).max() == pytest.approx(amp, rel=1e-3)
    assert zero_crossings(x, 0.1 * amp) == round(2 * cycles) - 1
    first = x[np.argmax(np.abs(x) > 0.1 * amp)]
    assert np.sign(first) == (1 if sign == "+" else -1)  # the sign is the first half-cycle's direction


def test_sampled_params_stay_in_range():
    rng = np.random.default_rng(1)
    for name in primitive_names():
        p = get_primitive(name)
        lo, hi = np.array(list(p.param_ranges.values())).T
        draws = np.stack([p.sample_params(rng) for _ in range(200)])
        assert np.all(draws >= lo) and np.all(draws <= hi)
        # they do vary: a uniform draw's SD is 0.29 (hi - lo), known to ~3% at 200 draws (> 9 SE above 0.2)
        assert draws.std(0).min() > 0.2 * (hi - lo).min()


def test_spec_parsing_and_canonical_form():
    spec = parse_spec(" reach+x:2 | reach+y*0.5 & circle-yz:1 ")
    assert spec.names == ["reach+x", "reach+y*0.5&circle-yz@+y"]
    np.testing.assert_allclose(spec.weights, [2, 1])
    np.testing.assert_allclose(spec.probabilities, [2 / 3, 1 / 3])
    assert spec.canonical == "reach+x:2|reach+y*0.5&circle-yz@+y:1"
    assert parse_spec(spec.canonical).canonical == spec.canonical
    assert parse_spec("reach+x|reach+y").canonical == "reach+x|reach+y"
    assert spec.param_names == ["part0.reach+x.distance", "part1.reach+y.distance", "part1.circle-yz@+y.radius"]
    desc = spec.describe()
    assert desc["parts"][1]["terms"][1]["param_ranges"] == {"radius": [0.05, 0.1]}


def test_params_are_nan_padded_per_part():
    spec = parse_spec("reach+x|circle-xy&shake+z")
    rng = np.random.default_rng(0)
    for _ in range(20):
        label, params = spec.sample(rng)
        assert params.shape == (3,)
        assert np.isnan(params).tolist() == ([False, True, True] if label == 0 else [True, False, False])


@pytest.mark.slow
def test_mixture_frequencies():
    spec = parse_spec("reach+x:3|reach+y:1|circle-xy:1")
    rng = np.random.default_rng(0)
    n = 20000
    labels = np.array([spec.sample(rng)[0] for _ in range(n)])
    freq, p = np.bincount(labels, minlength=3) / n, np.array([0.6, 0.2, 0.2])
    assert np.all(np.abs(freq - p) <= proportion_tolerance(p, n)), freq  # 4 SE: sqrt(p(1-p)/n)
    eq = parse_spec("reach+x|reach-x|shake+x|oscillate-z")
    labels = np.array([eq.sample(rng)[0] for _ in range(n)])
    assert np.all(np.abs(np.bincount(labels, minlength=4) / n - 0.25) <= proportion_tolerance(0.25, n))  # 4 SE


def test_superposition_is_sum_of_scaled_parts():
    spec = parse_spec("reach+x*0.75&circle-yz*0.25&shake+z")
    rng = np.random.default_rng(3)
    label, params = spec.sample(rng)
    got = spec.displacement(S, label, params)
    want = (0.75 * get_primitive("reach+x").displacement(S, params[0:1])
            + 0.25 * get_primitive("circle-yz").displacement(S, params[1:2])
            + get_primitive("shake+z").displacement(S, params[2:3]))
    np.testing.assert_allclose(got, want, atol=1e-15)
    assert np.abs(got).max() > 0.01


@pytest.mark.parametrize("bad", ["", "reach+w", "reach+x|", "reach+x&", "circle", "reach+x:0", "reach+x:-1",
                                 "reach+x:abc", "reach+x*-1", "reach+x*nan", "*2", "jump"])
def test_bad_specs_fail_with_valid_names(bad):
    with pytest.raises(MotioncompError) as e:
        parse_spec(bad)
    msg = str(e.value)
    assert "\n" not in msg
    if "weight" not in msg and "scale" not in msg:
        assert "reach+x" in msg and "circle-yz" in msg and "oscillate" in msg
