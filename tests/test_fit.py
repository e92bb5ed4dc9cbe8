"""Fitting composition weights: a known weight recovered on the analytic 2-D toy, `motioncomp fit` and
`compose --weights-from` end to end on tiny policies, and bad input refused with nothing written."""

import json

import numpy as np
import pytest
import torch
from cli_helpers import run_cli
from stats import mean_tolerance

from motioncomp.diffusion.train import TrainConfig, train_policy
from motioncomp.fit.objective import CRNObjective
from motioncomp.fit.optimise import fit_weights
from motioncomp.robot.fr3 import home_qpos
from motioncomp.runtime.errors import MotioncompError
from motioncomp.toy.analytic import GaussianMixtureDenoiser
from motioncomp.trajectories import TrajectorySet, load_trajectories, save_trajectories


def _points(x):
    return x.detach().numpy().astype(np.float64)[:, None, :]


@pytest.mark.parametrize("seed", [0, 1])
def test_blend_weight_of_two_gaussians_is_recovered_from_20_samples(seed):
    # Equal covariances: the blend p1^w p2^(1-w) is N(w m1 + (1-w) m2, s^2) at every noise level, so
    # the composed sampler draws the exact blend; the demos come from it at w = 0.3.
    m1, m2, w = np.array([-3.0, 0.0]), np.array([3.0, 0.0]), 0.3
    a, b = GaussianMixtureDenoiser.gaussian(m1, 0.25), GaussianMixtureDenoiser.gaussian(m2, 0.25)
    demos = np.random.default_rng(100 + seed).normal(w * m1 + (1 - w) * m2, 0.5, (20, 2))
    objective = CRNObjective([a, b], demos[:, None, :], _points, mode="blend", n=200, steps=20, seed=seed)
    result = fit_weights(objective, 2, "blend", budget=30)
    # The fit matches the demos' mean x = 3 - 6w: SE(w) = sqrt(0.5²/20 + 0.5²/200) / 6 = 0.020 (the demos and the
    # objective's 200 samples; 0.018 measured over 30 seeds), so 4 SE = 0.078 (the equal blend 0.5 is 10 SE away)
    assert abs(result.weights[0] - w) < mean_tolerance(0.5, 1 / (1 / 20 + 1 / 200)) / 6, result.weights
    assert result.evaluations <= 30 and len(objective.trace) == result.evaluations
    assert result.value == min(e["value"] for e in result.trace)


def test_common_random_numbers_make_the_objective_repeatable_and_the_budget_binds():
    a, b = GaussianMixtureDenoiser.gaussian([-3, 0], 0.25), GaussianMixtureDenoiser.gaussian([3, 0], 0.25)
    demos = np.random.default_rng(0).normal([0.0, 0.0], 0.5, (10, 1, 2))
    objective = CRNObjective([a, b], demos, _points, mode="blend", n=50, steps=10, seed=3)
    assert objective([0.4, 0.6]) == objective([0.4, 0.6])
    # demos sit at the w = 0.5 blend's mean, w = 0.9 puts the samples' mean 2.4 away (14 SE of the means' difference)
    assert objective([0.5, 0.5]) < objective([0.9, 0.1])
    assert fit_weights(objective, 2, "blend", budget=3).evaluations == 3
    with pytest.raises(MotioncompError, match="budget"):
        fit_weights(objective, 2, "blend", budget=0)


def _dataset(path, horizon, seed, n=24, dof=7):
    rng = np.random.default_rng(seed)
    q0 = home_qpos()[None] + 0.05 * rng.standard_normal((n, 7))
    s = np.linspace(0, 1, horizon + 1)[None, :, None]
    q = q0[:, None] + 0.3 * rng.standard_normal((n, 1, 7)) * np.sin(np.pi * s / 2)
    save_trajectories(path, TrajectorySet(q=q[..., :dof], meta={"robot": "fr3", "spec": f"synthetic{seed}", "dt": 0.05}))
    return path


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("fit")
    out = {"root": root}
    for name, horizon, seed in [("a", 16, 0), ("b", 16, 1), ("h24", 24, 2)]:
        cfg = TrainConfig(preset="tiny", steps=10, batch_size=8, seed=seed, device="cpu", ema_decay=0.5,
                          warmup=2, log_every=5, val_every=5, save_every=5)
        train_policy(_dataset(root / f"data_{name}", horizon, seed), root / f"run_{name}", cfg, progress=False)
        out[name] = root / f"run_{name}"
    out["demos"] = _dataset(root / "demos.npz", 16, 7, n=4)
    return out


def _run(argv, capsys):
    return run_cli(argv, capsys)


FAST = ["--budget", "4", "--samples-per-state", "2", "--steps", "4", "--device", "cpu"]


def test_fit_then_compose_with_the_fitted_weights(runs, capsys, tmp_path):
    fit = tmp_path / "FIT.json"
    code, cap = _run(["fit", str(runs["a"]), str(runs["b"]), "--demos", str(runs["demos"]), "--out", str(fit), *FAST],
                     capsys)
    assert code == 0, cap.err
    doc = json.loads(fit.read_text())
    assert doc["mode"] == "blend" and len(doc["weights"]) == 2 and abs(sum(doc["weights"]) - 1) < 1e-9
    assert doc["optimiser"]["evaluations"] == len(doc["trace"]) <= 4 and doc["demos"]["k"] == 4
    assert doc["mmd_fk"] == min(e["mmd_fk"] for e in doc["trace"])
    assert [len(p["sha256"]) for p in doc["policies"]] == [64, 64] and doc["objective"]["seed"] == 0
    out = tmp_path / "composed.npz"
    code, cap = _run(["compose", str(runs["a"]), str(runs["b"]), "--weights-from", str(fit), "--n", "3",
                      "--out", str(out), "--no-progress", "--device", "cpu"], capsys)
    assert code == 0, cap.err
    assert np.allclose(load_trajectories(out).meta["normalised_weights"], doc["weights"])
    # swapped order: the hashes no longer match
    code, cap = _run(["compose", str(runs["b"]), str(runs["a"]), "--weights-from", str(fit), "--n", "3",
                      "--out", str(tmp_path / "x.npz"), "--no-progress"], capsys)
    assert code == 2 and "content hash differs" in cap.err and len(cap.err.strip().splitlines()) == 1
    assert not (tmp_path / "x.npz").exists()


def test_include_fewshot_adds_a_fine_tuned_policy(runs, capsys, tmp_path):
    fit, shot = tmp_path / "FIT.json", tmp_path / "shot"
    code, cap = _run(["fit", str(runs["a"]), str(runs["b"]), "--demos", str(runs["demos"]), "--out", str(fit),
                      "--include-fewshot", "--fewshot-out", str(shot), "--fewshot-steps", "3", *FAST], capsys)
    assert code == 0, cap.err
    doc = json.loads(fit.read_text())
    assert len(doc["weights"]) == 3 and len(doc["singles"]) == 2 and doc["fewshot"]["k"] == 4
    assert doc["fewshot"]["base"] == min(doc["singles"], key=lambda s: s["mmd_fk"])["run"]
    assert (shot / "model.safetensors").is_file()
    out = tmp_path / "c.npz"
    code, cap = _run(["compose", str(runs["a"]), str(runs["b"]), str(shot), "--weights-from", str(fit), "--n", "2",
                      "--out", str(out), "--no-progress", "--device", "cpu"], capsys)
    assert code == 0, cap.err
    (shot / "config.json").write_text((shot / "config.json").read_text().replace('"step"', '"step" ', 1))
    code, cap = _run(["compose", str(runs["a"]), str(runs["b"]), str(shot), "--weights-from", str(fit), "--n", "2",
                      "--out", str(tmp_path / "d.npz"), "--no-progress"], capsys)
    assert code == 2 and "policy 3" in cap.err


@pytest.mark.parametrize("case,message", [
    ("dof", "joints"), ("horizon", "horizon"), ("one", "at least 2"), ("incompatible", "cannot compose"),
    ("budget", "budget"), ("mode", "fitted in blend mode"),
])
def test_bad_input_is_one_line_and_writes_nothing(runs, capsys, tmp_path, case, message):
    demos, pols, extra = runs["demos"], [runs["a"], runs["b"]], []
    if case == "dof":
        demos = _dataset(tmp_path / "d6.npz", 16, 3, n=4, dof=6)
    elif case == "horizon":
        demos = _dataset(tmp_path / "d24.npz", 24, 3, n=4)
    elif case == "one":
        demos = _dataset(tmp_path / "d1.npz", 16, 3, n=1)
    elif case == "incompatible":
        pols = [runs["a"], runs["h24"]]
    elif case == "budget":
        extra = ["--budget", "0"]
    out = tmp_path / "FIT.json"
    if case == "mode":  # a blend FIT.json used for a product composition
        assert _run(["fit", *map(str, pols), "--demos", str(demos), "--out", str(out), *FAST], capsys)[0] == 0
        argv = ["compose", *map(str, pols), "--weights-from", str(out), "--mode", "product", "--out",
                str(tmp_path / "c.npz")]
        out = tmp_path / "c.npz"
    else:
        argv = ["fit", *map(str, pols), "--demos", str(demos), "--out", str(out), *FAST, *extra]
    code, cap = _run(argv, capsys)
    assert code == 2 and message in cap.err and len(cap.err.strip().splitlines()) == 1, cap.err
    assert not out.exists()


def test_training_from_scratch_keeps_the_template_sizes_but_not_its_weights(runs, tmp_path):
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.fit.fewshot import FinetuneConfig, train_from_scratch

    demos = load_trajectories(runs["demos"])
    c = FinetuneConfig(steps=4, batch_size=4, lr=1e-3, seed=5)
    info = train_from_scratch(runs["a"], demos, tmp_path / "s1", c)
    again = train_from_scratch(runs["a"], demos, tmp_path / "s2", c)
    template, fresh = load_policy(runs["a"]), load_policy(tmp_path / "s1")
    assert info["k"] == 4 and info["steps"] == 4 and info["base"] is None and info["loss"] == again["loss"]
    assert fresh.config["fewshot"]["from_scratch"] is True and fresh.config["step"] == 4
    assert fresh.signature == template.signature  # same sizes, schedule and representation: they compose
    ours, theirs = fresh.model.state_dict(), template.model.state_dict()
    assert ours.keys() == theirs.keys()
    assert all(not torch.equal(ours[k], theirs[k]) for k in ours if ours[k].dtype.is_floating_point and
               theirs[k].abs().sum() > 0)
    second = load_policy(tmp_path / "s2").model.state_dict()
    assert all(torch.equal(ours[k], second[k]) for k in ours)  # same seed, same network
