"""Training, checkpoints, resume, the validation split and their one-line errors."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file, save_file

from motioncomp.data.split import split_indices
from motioncomp.diffusion import train as train_mod
from motioncomp.diffusion.checkpoint import load_policy, load_train_state, read_config
from motioncomp.diffusion.representation import DEFAULT_COEFFS
from motioncomp.diffusion.train import TrainConfig, train_policy
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet, save_trajectories


def synthetic(n=24, L=16, seed=0, amplitude=0.3) -> TrajectorySet:
    """Smooth minimum-jerk joint moves from random starts near home (stands in for generated demos)."""
    from motioncomp.robot.fr3 import home_qpos

    rng = np.random.default_rng(seed)
    q0 = home_qpos() + 0.05 * rng.standard_normal((n, 7))
    s = np.linspace(0, 1, L + 1)
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    d = amplitude * (np.array([1.0, -0.5, 0, 1.0, 0, 0.5, 0]) + 0.1 * rng.standard_normal((n, 7)))
    q = q0[:, None] + d[:, None] * shape[None, :, None]
    return TrajectorySet(q=q, ee=np.zeros((n, L + 1, 3)), label=np.zeros(n, dtype=int),
                         meta={"robot": "franka_fr3", "spec": "synthetic", "dt": 0.05})


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("data") / "synthetic"
    save_trajectories(path, synthetic())
    return path


def tiny(**kw) -> TrainConfig:
    # one thread: the tiny model gains nothing from two, and loses a lot when the cores are shared
    base = dict(preset="tiny", steps=12, batch_size=8, log_every=1, val_every=4, save_every=4, warmup=4, threads=1)
    base.update(kw)
    return TrainConfig(**base)


def losses(run: Path) -> list[tuple[int, float]]:
    return [(r["step"], r["loss"]) for r in map(json.loads, (run / "log.jsonl").read_text().splitlines())]


@pytest.fixture(scope="module")
def run_dir(data_dir, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "full"
    train_policy(data_dir, out, tiny(), progress=False)
    return out


def test_split_is_deterministic_disjoint_and_complete():
    tr, va = split_indices(250, 0.2, 0)
    assert len(va) == 50 and len(tr) == 200
    assert set(tr).isdisjoint(va) and set(tr) | set(va) == set(range(250))
    tr2, va2 = split_indices(250, 0.2, 0)
    assert np.array_equal(va, va2) and np.array_equal(tr, tr2)
    assert not np.array_equal(split_indices(250, 0.2, 1)[1], va)
    assert len(split_indices(3, 0.2)[1]) == 1  # rounds up to one held-out demo
    with pytest.raises(MotioncompError):
        split_indices(0)
    with pytest.raises(MotioncompError):
        split_indices(10, 1.0)


def test_run_dir_contents(run_dir, data_dir):
    cfg = read_config(run_dir)
    for key in ("preset", "model", "schedule", "representation", "horizon", "dof", "robot", "dataset", "version"):
        assert key in cfg
    assert cfg["step"] == 12 and cfg["horizon"] == 16 and cfg["dof"] == 7
    assert cfg["dataset"]["n_train"] + cfg["dataset"]["n_val"] == 24
    assert cfg["dataset"]["meta"]["spec"] == "synthetic"
    log = [json.loads(line) for line in (run_dir / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in log] == list(range(1, 13))
    assert sum("val_loss" in r for r in log) == 3
    assert all(np.isfinite(r["loss"]) for r in log)


def test_saved_weights_are_the_ema_and_load_identically(run_dir):
    state = load_train_state(run_dir)
    saved = load_file(run_dir / "model.safetensors")
    for k, v in state["ema"].items():
        assert torch.equal(saved[k], v)
    assert any(not torch.equal(state["model"][k], state["ema"][k]) for k in saved)
    a, b = load_policy(run_dir), load_policy(run_dir)
    g = torch.Generator().manual_seed(0)
    x, t = torch.randn(4, DEFAULT_COEFFS, 7, generator=g), torch.randint(0, 100, (4,), generator=g)
    q0 = torch.from_numpy(synthetic(n=4).q0).float()
    out = a.eps(x, t, q0)
    assert out.abs().sum() > 0 and torch.equal(out, b.eps(x, t, q0))
    assert a.event_shape == (DEFAULT_COEFFS, 7) and a.clip_range == a.representation.clip_range
    assert set(a.signature) == {"horizon", "dof", "robot", "schedule", "representation"}


def test_same_seed_same_weights(data_dir, run_dir, tmp_path):
    train_policy(data_dir, tmp_path / "again", tiny(), progress=False)
    assert losses(tmp_path / "again") == losses(run_dir)
    train_policy(data_dir, tmp_path / "other", tiny(seed=1), progress=False)
    assert losses(tmp_path / "other") != losses(run_dir)


@pytest.mark.slow
def test_training_lowers_the_held_out_loss(data_dir, tmp_path):
    # well below that of the fresh model (ε = σ_t x_t)
    train_policy(data_dir, tmp_path / "longer", tiny(steps=100, lr=3e-3, log_every=50, val_every=50), progress=False)
    trained = [json.loads(line)["val_loss"] for line in (tmp_path / "longer" / "log.jsonl").read_text().splitlines()]
    fresh = _fresh_val_loss(tmp_path / "longer", data_dir)
    assert trained[-1] < 0.75 * fresh  # measured 0.03-0.08 (3 training seeds x 4 draws of t and noise): 10x below


def test_resume_after_a_kill_continues_the_same_curve(data_dir, run_dir, tmp_path, monkeypatch):
    out = tmp_path / "killed"
    real = train_mod.lr_at

    def killed_at_step_7(step, c):
        if step == 7:
            raise KeyboardInterrupt  # between the save at step 4 and the one at 8
        return real(step, c)

    monkeypatch.setattr(train_mod, "lr_at", killed_at_step_7)
    with pytest.raises(KeyboardInterrupt):
        train_policy(data_dir, out, tiny(), progress=False)
    monkeypatch.setattr(train_mod, "lr_at", real)
    assert load_train_state(out)["step"] == 4
    assert [s for s, _ in losses(out)] == list(range(1, 8))  # logged past the last save
    summary = train_policy(data_dir, out, tiny(), resume=True, progress=False)
    assert summary["step"] == 12
    assert losses(out) == losses(run_dir)
    a, b = load_file(out / "model.safetensors"), load_file(run_dir / "model.safetensors")
    assert all(torch.equal(a[k], b[k]) for k in a)
    # more steps on a finished run extend it
    train_policy(data_dir, out, tiny(steps=14), resume=True, progress=False)
    assert [s for s, _ in losses(out)] == list(range(1, 15))


def _fresh_val_loss(run: Path, data: Path) -> float:
    from motioncomp.data.split import split_indices
    from motioncomp.diffusion.checkpoint import build_model
    from motioncomp.trajectories import load_trajectories

    policy = load_policy(run)
    ts = load_trajectories(data)
    _, val = split_indices(len(ts))
    rep, s = policy.representation, policy.schedule
    x = torch.from_numpy(rep.encode(ts.q[val])).float()
    c = torch.from_numpy(rep.normalise_obs(ts.q0[val])).float()
    return train_mod.validation_loss(build_model(policy.config), s, x, c, train_mod.loss_weights(s, "v"))


def test_run_dir_protection(data_dir, run_dir, tmp_path):
    with pytest.raises(MotioncompError, match="already holds a run"):
        train_policy(data_dir, run_dir, tiny(), progress=False)
    with pytest.raises(MotioncompError, match="nothing to resume|no run directory"):
        train_policy(data_dir, tmp_path / "new", tiny(), resume=True, progress=False)
    with pytest.raises(MotioncompError, match="batch_size"):
        train_policy(data_dir, run_dir, tiny(batch_size=4), resume=True, progress=False)
    other = tmp_path / "other_data"
    save_trajectories(other, synthetic(seed=5))
    with pytest.raises(MotioncompError, match="different data"):
        train_policy(other, run_dir, tiny(), resume=True, progress=False)


@pytest.mark.parametrize("q, match", [
    (np.zeros((10, 17, 6)), "6 joints"),
    (np.zeros((1, 17, 7)), "at least 2"),
    (np.zeros((10, 15, 7)), "multiple of the patch"),
])
def test_bad_datasets(tmp_path, q, match):
    save_trajectories(tmp_path / "bad", TrajectorySet(q=q))
    with pytest.raises(MotioncompError, match=match):
        train_policy(tmp_path / "bad", tmp_path / "run", tiny(), progress=False)


def test_bad_settings(data_dir, tmp_path):
    for kw in ({"steps": 0}, {"batch_size": -1}, {"lr": 0.0}, {"threads": 0}, {"val_fraction": 1.0}):
        with pytest.raises(MotioncompError):
            train_policy(data_dir, tmp_path / "r", tiny(**kw), progress=False)
    with pytest.raises(MotioncompError, match="unknown preset"):
        train_policy(data_dir, tmp_path / "r", tiny(preset="huge"), progress=False)


def test_bad_checkpoints(run_dir, tmp_path):
    import shutil

    with pytest.raises(MotioncompError, match="no run directory"):
        load_policy(tmp_path / "missing")
    broken = tmp_path / "broken"
    shutil.copytree(run_dir, broken)
    (broken / "model.safetensors").write_bytes(b"not a safetensors file")
    with pytest.raises(MotioncompError, match="corrupt weights"):
        load_policy(broken)
    (broken / "model.safetensors").unlink()
    with pytest.raises(MotioncompError, match="no weights"):
        load_policy(broken)
    tensors = load_file(run_dir / "model.safetensors")
    name = next(iter(tensors))
    tensors[name] = torch.full_like(tensors[name], float("nan"))
    save_file(tensors, broken / "model.safetensors")
    with pytest.raises(MotioncompError, match="NaN"):
        load_policy(broken)
    (broken / "config.json").write_text("{not json")
    with pytest.raises(MotioncompError, match="corrupt JSON"):
        load_policy(broken)
    (broken / "train_state.pt").write_bytes(b"garbage")
    with pytest.raises(MotioncompError, match="corrupt training state"):
        load_train_state(broken)


def test_resuming_a_delta_q_run_needs_its_representation(data_dir, tmp_path):
    import json

    out = tmp_path / "legacy"
    train_policy(data_dir, out, tiny(steps=4, representation="delta_q"), progress=False)
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["representation"]["kind"] == "delta_q"
    del cfg["train"]["representation"]  # as written before the field existed
    (out / "config.json").write_text(json.dumps(cfg))
    with pytest.raises(MotioncompError, match="--representation delta_q"):
        train_policy(data_dir, out, tiny(steps=8), resume=True, progress=False)
    assert train_policy(data_dir, out, tiny(steps=8, representation="delta_q"), resume=True,
                        progress=False)["step"] == 8


def test_a_sixteen_point_run_loads_and_resumes_under_the_twelve_point_default(data_dir, tmp_path):
    import json

    from motioncomp.robot.fr3 import home_qpos

    out = tmp_path / "k16"
    train_policy(data_dir, out, tiny(steps=4, representation="bspline:16"), progress=False)
    cfg = json.loads((out / "config.json").read_text())
    cfg["train"]["representation"] = "bspline"  # as written when the default was 16 control points
    (out / "config.json").write_text(json.dumps(cfg))
    policy = load_policy(out)
    assert DEFAULT_COEFFS == 12 and policy.event_shape == (16, 7)
    q0 = home_qpos()[None]
    q = policy.representation.decode(np.zeros((1, 16, 7)), q0)
    assert q.shape == (1, cfg["horizon"] + 1, 7) and np.array_equal(q[:, 0], q0)
    with pytest.raises(MotioncompError, match="'bspline:16' representation, this run 'bspline:12' "
                                              r"\(pass --representation bspline:16\)"):
        train_policy(data_dir, out, tiny(steps=8), resume=True, progress=False)
    assert train_policy(data_dir, out, tiny(steps=8, representation="bspline:16"), resume=True,
                        progress=False)["step"] == 8
