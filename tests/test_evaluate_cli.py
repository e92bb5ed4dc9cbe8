"""`motioncomp evaluate` end to end on trajectory files."""

import json

import numpy as np
import pytest

from motioncomp.cli.main import main
from motioncomp.metrics import mmd_config, mmd_ee, mmd_fk, trajectory_jerk
from motioncomp.metrics.evaluate import evaluate_sets
from motioncomp.robot.fr3 import home_qpos
from motioncomp.trajectories import TrajectorySet, save_trajectories


def paths(seed, n, states=9):
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, states)[None, :, None]
    return home_qpos() + rng.normal(0, 0.1, (n, 1, 7)) + s * rng.normal(0, 0.3, (n, 1, 7))


def test_evaluate_round_trip(tmp_path, capsys):
    X, Y = paths(0, 12), paths(1, 10)
    save_trajectories(tmp_path / "a.npz", TrajectorySet(q=X))
    save_trajectories(tmp_path / "b", TrajectorySet(q=Y, meta={"spec": "synthetic"}))  # a dataset dir
    out = tmp_path / "res" / "eval.json"
    main(["evaluate", str(tmp_path / "a.npz"), str(tmp_path / "b"), "--gamma", "2", "--bootstrap", "30",
          "--seed", "4", "--duration-paths", "3", "--json", str(out)])
    printed = capsys.readouterr().out
    assert "MMD-FK" in printed and "independent" in printed and "CI" in printed
    res = json.loads(out.read_text())
    assert res["value"] == pytest.approx(mmd_fk(X, Y, gamma=2.0), abs=1e-12)
    assert res["mmd_ee"] == pytest.approx(mmd_ee(X, Y, gamma=2.0), abs=1e-12)
    assert res["mmd_config"] == pytest.approx(mmd_config(X, Y, gamma=2.0), abs=1e-12)
    assert res["gamma"] == 2.0 and res["m"] == 12 and res["n"] == 10 and res["states"] == 9
    assert res["control_points"] == ["fr3_link3", "fr3_link4", "fr3_link5", "fr3_link7", "attachment_site"]
    assert res["protocol"] == "independent" and res["shared_q0_fraction"] == 0.0
    ci = res["ci"]
    assert ci["n_boot"] == 30 and ci["seed"] == 4 and ci["level"] == 0.95
    # replicates centre on the value, so it leaves the 2.5-97.5% range of 30 only if <= 1 falls on one side: p ~ 6e-8
    assert ci["low"] <= res["value"] <= ci["high"]
    assert f"{res['value']:.6f}" in printed
    sharp = res["sharp"]
    assert sharp["gamma"] == 100.0 and sharp["value"] == pytest.approx(mmd_fk(X, Y, gamma=100.0), abs=1e-12)
    assert sharp["ci"]["n_boot"] == 30 and sharp["ci"]["low"] <= sharp["value"] <= sharp["ci"]["high"]
    sm = res["smoothness"]
    assert sm["samples"]["n"] == 12 and sm["reference"]["n"] == 10 and sm["samples"]["duration_paths"] == 3
    assert sm["jerk_ratio"] == pytest.approx(trajectory_jerk(X).mean() / trajectory_jerk(Y).mean())
    medians = sm["samples"]["duration_median"], sm["reference"]["duration_median"]
    assert sm["duration_ratio"] == pytest.approx(medians[0] / medians[1])
    assert sm["samples"]["endpoint"] is None  # spec "synthetic" has no known end
    assert "(sharp)" in printed and "jerk ratio" in printed and "duration median" in printed


def tight(seed, n, states=65):
    """Paths that all make nearly the same 0.3 rad move per joint from near the home pose."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, states)[None, :, None]
    return home_qpos() + rng.normal(0, 0.003, (n, 1, 7)) + s * (0.3 + rng.normal(0, 0.003, (n, 1, 7)))


def test_sharp_gamma_sees_centimetres_and_reach_end_points(tmp_path):
    X, Y = tight(0, 20), tight(1, 20)
    Y[:, :, 0] += 0.03  # the base joint: every control point moves by 1-2 cm
    res = evaluate_sets(TrajectorySet(q=Y), TrajectorySet(q=X, meta={"spec": "reach+x"}), duration_paths=2)
    # gamma = 1 barely sees it, gamma = 100 does: 0.022 and 0.72, 13 and 6 SD (spread over 30 seeds) from the bounds
    assert res["value"] < 0.05 and res["sharp"]["value"] > 0.5
    sm = res["smoothness"]
    ep = sm["samples"]["endpoint"]  # samples without a spec take the reference's
    assert ep["spec"] == "reach+x" and ep["off_axis_median"] > 0.01
    # the same move made twice: 2% is 7 SD of the ratio (0.0028 over 30 seeds)
    assert sm["duration_ratio"] == pytest.approx(1.0, rel=0.02) and sm["samples"]["duration_paths"] == 2
    out = tmp_path / "eval.json"
    main(["evaluate", str(_save(tmp_path / "a.npz", X[:, :3])), str(_save(tmp_path / "b.npz", Y[:, :3])),
          "--duration-paths", "0", "--json", str(out)])
    assert json.loads(out.read_text())["smoothness"] is None  # under 4 states: no third difference


def _save(path, q):
    save_trajectories(path, TrajectorySet(q=q))
    return path


def test_paired_protocol_and_no_bootstrap():
    X, Y = paths(2, 8), paths(3, 8)
    Y[:, 0] = X[np.random.default_rng(0).permutation(8), 0]
    res = evaluate_sets(TrajectorySet(q=X), TrajectorySet(q=Y), duration_paths=0)
    assert res["protocol"] == "paired" and res["shared_q0_fraction"] == 1.0 and res["ci"] is None
    # samples at a subset of Y's own states
    sub = evaluate_sets(TrajectorySet(q=X[:4]), TrajectorySet(q=Y), duration_paths=0)
    assert sub["protocol"] == "partly paired" and sub["shared_q0_fraction"] == 1.0


@pytest.mark.parametrize("problem", ["missing", "too_few", "duration_paths", "sharp_gamma"])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, problem):
    good = tmp_path / "good.npz"
    save_trajectories(good, TrajectorySet(q=paths(4, 5)))
    other = tmp_path / "nope.npz"
    if problem == "too_few":
        save_trajectories(other, TrajectorySet(q=paths(5, 1)))
    extra = {"duration_paths": ["--duration-paths", "-1"], "sharp_gamma": ["--sharp-gamma", "0"]}.get(problem, [])
    if extra:
        other = good
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", str(good), str(other), *extra])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("motioncomp: error:") and "\n" not in err
    expected = {"missing": "nope.npz", "too_few": "at least 2", "duration_paths": ">= 0", "sharp_gamma": "gamma"}
    assert expected[problem] in err
