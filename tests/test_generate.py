"""Generated demonstrations: primitive geometry on the IK result, determinism, --q0, bad input."""

import json

import numpy as np
import pytest

from motioncomp.cli.main import main
from motioncomp.data.generate import generate_demonstrations
from motioncomp.data.spec import parse_spec
from motioncomp.robot.fr3 import joint_limits
from motioncomp.robot.ik import DiffIK
from motioncomp.robot.workspace import home_rotation, random_initial_states
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import load_trajectories

AX = {"x": 0, "y": 1, "z": 2}
L = 64
TOL = 1e-3  # metres; the IK tracks to ~0.1 mm, demos are accepted up to 5 mm


def gen(spec, n=None, seed=0, **kw):
    n = 2 if n is None and "q0" not in kw else n
    return generate_demonstrations(spec, n, seed=seed, progress=False, **kw)


def zero_crossings(x, threshold):
    signs = np.sign(x[np.abs(x) > threshold])
    return int(np.count_nonzero(np.diff(signs)))


def check_common(ts):
    n = len(ts)
    assert ts.q.shape == (n, L + 1, 7) and ts.ee.shape == (n, L + 1, 3)
    assert ts.label.shape == (n,) and ts.params.shape[0] == n
    lo, hi = joint_limits()
    assert np.all(ts.q >= lo) and np.all(ts.q <= hi)
    assert ts.meta["tracking_error_m"]["max"] <= 5e-3


@pytest.mark.parametrize("name", ["reach+x", "reach-x", "reach+y", "reach-y", "reach+z", "reach-z"])
def test_reach_geometry(name):
    ts = gen(name)
    check_common(ts)
    axis, sign = AX[name[-1]], (1.0 if name[-2] == "+" else -1.0)
    for ee, params in zip(ts.ee, ts.params):
        d = ee - ee[0]
        assert sign * d[-1, axis] == pytest.approx(params[0], abs=TOL)
        assert 0.15 - TOL <= sign * d[-1, axis] <= 0.25 + TOL
        assert np.abs(np.delete(d, axis, axis=1)).max() < TOL


@pytest.mark.parametrize("name", ["circle-yz", "circle-yz@-z", "circle-xz@-x", "circle-xz@+z", "circle-xy@-y"])
def test_circle_geometry(name):
    spec = parse_spec(name)
    plane, toward = spec.names[0][7:9], spec.names[0][10:]
    u = np.zeros(3)
    u[AX[toward[1]]] = 1.0 if toward[0] == "+" else -1.0
    normal = ({0, 1, 2} - {AX[plane[0]], AX[plane[1]]}).pop()
    ts = gen(spec)
    check_common(ts)
    for ee, params in zip(ts.ee, ts.params):
        r, d = params[0], ee - ee[0]
        assert np.abs(d[:, normal]).max() < TOL  # stays in its plane
        np.testing.assert_allclose(np.linalg.norm(d - r * u, axis=1), r, atol=TOL)  # at its radius about r*u
        assert np.linalg.norm(d[-1]) < TOL  # closes
        far = d[np.argmax(np.linalg.norm(d, axis=1))]
        np.testing.assert_allclose(far, 2 * r * u, atol=2 * TOL)  # the centre lies on the suffix side


@pytest.mark.parametrize("name,cycles", [("shake+x", 3), ("shake-z", 3), ("oscillate+y", 1.5), ("oscillate-x", 1.5)])
def test_shake_oscillate_geometry(name, cycles):
    ts = gen(name)
    check_common(ts)
    axis = AX[name[-1]]
    for ee, params in zip(ts.ee, ts.params):
        amp, d = params[0], ee - ee[0]
        x = d[:, axis]
        assert np.abs(x).max() == pytest.approx(amp, abs=max(TOL, 0.03 * amp))
        assert zero_crossings(x, 0.1 * amp) == round(2 * cycles) - 1
        assert np.abs(np.delete(d, axis, axis=1)).max() < TOL
        assert np.linalg.norm(d[-1]) < TOL  # returns to the start


def test_superposition_on_generated_data_matches_the_sum():
    spec = parse_spec("reach+x*0.75&circle-yz*0.25|shake+y&oscillate-z")
    ts = gen(spec, n=3, seed=5)
    check_common(ts)
    s = np.arange(L + 1) / L
    for ee, label, params in zip(ts.ee, ts.label, ts.params):
        np.testing.assert_allclose(ee - ee[0], spec.displacement(s, label, params), atol=TOL)


def test_same_seed_gives_identical_arrays_for_any_worker_count():
    a = gen("reach+x|circle-xy@-y", n=4, seed=7)
    b = gen("reach+x|circle-xy@-y", n=4, seed=7, workers=2)
    for k in ("q", "ee", "label", "params"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert json.dumps(a.meta) == json.dumps(b.meta)
    c = gen("reach+x|circle-xy@-y", n=4, seed=8)
    assert not np.array_equal(a.q, c.q)


def test_rejections_are_counted_and_resampled_at_the_same_q0():
    q0 = random_initial_states(4, np.random.default_rng(2), DiffIK())
    first = gen("circle-xz", q0=q0, seed=1)
    threshold = float(np.median(first.meta["per_demo_max_error_m"]))
    ts = gen("circle-xz", q0=q0, seed=1, max_error=threshold)
    np.testing.assert_array_equal(ts.q[:, 0], q0)
    rej = ts.meta["rejections"]
    assert rej["count"] > 0
    assert rej["rate"] == pytest.approx(rej["count"] / (4 + rej["count"]))
    assert max(ts.meta["per_demo_max_error_m"]) <= threshold


def test_impossible_demo_fails_clearly():
    ik = DiffIK()
    q_far, err = ik.solve([0.70, 0.0, 0.45], home_rotation(ik))  # near the edge: no room for a 15 cm reach
    assert err < 1e-3
    with pytest.raises(MotioncompError, match="could not track 'reach\\+x'.*3 attempts"):
        gen("reach+x", q0=q_far[None], max_attempts=3)


def test_cli_generate_with_q0_round_trip(tmp_path, capsys):
    q0 = random_initial_states(3, np.random.default_rng(4), DiffIK())
    np.save(tmp_path / "q0.npy", q0)
    out = tmp_path / "ds"
    main(["generate", "--primitive", "reach+y|shake+z", "--q0", str(tmp_path / "q0.npy"), "--out", str(out),
          "--seed", "3", "--no-progress"])
    assert "wrote 3 demonstrations" in capsys.readouterr().out
    with np.load(out / "episodes.npz") as z:
        assert set(z.files) == {"q", "ee", "label", "params", "meta"}  # the metadata is inside too
        np.testing.assert_array_equal(z["q"][:, 0], q0)
        assert z["params"].shape == (3, 2)
    meta = json.loads((out / "meta.json").read_text())
    for key in ("robot", "dt", "L", "spec", "spec_description", "seed", "version", "tracking_error_m",
                "rejections", "param_names", "label_names"):
        assert key in meta
    assert meta["L"] == L and meta["dt"] == 0.05 and meta["seed"] == 3 and meta["spec"] == "reach+y|shake+z"
    assert meta["param_names"] == ["part0.reach+y.distance", "part1.shake+z.amplitude"]
    assert set(meta["tracking_error_m"]) == {"mean", "p95", "max"}
    # a trajectory set works as --q0 too: its q[:, 0]
    main(["generate", "--primitive", "circle-xy", "--q0", str(out), "--out", str(tmp_path / "b.npz"), "--no-progress"])
    np.testing.assert_array_equal(load_trajectories(tmp_path / "b.npz").q0, q0)


@pytest.mark.parametrize("args,needle", [
    (["--primitive", "reach+w"], "valid: reach+x"),
    (["--primitive", "reach+x", "--q0", "/nonexistent/q0.npy"], "not found"),
    (["--primitive", "reach+x", "--n", "0"], "--n must be > 0"),
    (["--primitive", "reach+x", "--n", "-5"], "--n must be > 0"),
    (["--primitive", "reach+x", "--horizon", "0"], "horizon"),
])
def test_cli_bad_input_exits_2_with_one_line(tmp_path, capsys, args, needle):
    with pytest.raises(SystemExit) as e:
        main(["generate", *args, "--out", str(tmp_path / "ds"), "--no-progress"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("motioncomp: error:") and needle in err and err.count("\n") == 1
    assert not (tmp_path / "ds").exists()


def test_cli_bad_q0_shapes(tmp_path, capsys):
    np.save(tmp_path / "bad.npy", np.zeros((3, 5)))
    np.save(tmp_path / "ok.npy", random_initial_states(2, np.random.default_rng(0), DiffIK()))
    for args, needle in ((["--q0", str(tmp_path / "bad.npy")], "shape"),
                         (["--q0", str(tmp_path / "ok.npy"), "--n", "5"], "does not match")):
        with pytest.raises(SystemExit) as e:
            main(["generate", "--primitive", "reach+x", *args, "--out", str(tmp_path / "ds"), "--no-progress"])
        assert e.value.code == 2 and needle in capsys.readouterr().err
