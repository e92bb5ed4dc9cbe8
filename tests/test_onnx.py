"""ONNX policies: export of tiny runs, ε parity with torch on random inputs, ``sample``/``compose --backend
onnxruntime`` equal to the torch backend, and the refusals (mismatched weights, outputs of another kind)."""

import json
import shutil

import numpy as np
import pytest
import torch

from cli_helpers import run_cli
from motioncomp.deploy import OnnxPolicy, export_onnx
from motioncomp.deploy.onnx_export import example_inputs
from motioncomp.diffusion.checkpoint import load_policy
from motioncomp.diffusion.train import TrainConfig, train_policy
from motioncomp.trajectories import load_trajectories
from test_compose_cli import _dataset  # smooth synthetic trajectories near home


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two tiny runs (a few steps, so their ε is not the fresh network's) and their ONNX exports."""
    root = tmp_path_factory.mktemp("onnx")
    out = {}
    for name, seed in (("a", 0), ("b", 1)):
        cfg = TrainConfig(preset="tiny", steps=6, batch_size=8, seed=seed, device="cpu", ema_decay=0.5, warmup=2,
                          threads=1)
        train_policy(_dataset(root / f"data_{name}", 16, seed), root / f"run_{name}", cfg, progress=False)
        out[name] = root / f"run_{name}"
        out[f"onnx_{name}"] = export_onnx(out[name], root / f"onnx_{name}")
    return out


def test_onnx_eps_equals_torch_on_random_inputs(runs):
    torch_policy, onnx_policy = load_policy(runs["a"]), OnnxPolicy(runs["onnx_a"])
    assert onnx_policy.signature == torch_policy.signature and onnx_policy.event_shape == torch_policy.event_shape
    for batch in (1, 7, 64):  # dynamic batch
        x, t, q0 = example_inputs(torch_policy, batch, seed=batch)
        ref = torch_policy.eps(x, t, q0)
        assert ref.abs().max() > 0.1  # not a trivially small output
        assert (onnx_policy.eps(x, t, q0) - ref).abs().max() <= 1e-5
    x, _, q0 = example_inputs(torch_policy, 3)
    assert torch.allclose(onnx_policy.eps(x, torch.tensor(5), q0[:1]), torch_policy.eps(x, torch.tensor(5), q0[:1]),
                          rtol=0, atol=1e-5)  # a scalar t and one q0 broadcast over the batch
    meta = json.loads((runs["onnx_a"] / "normalisation.json").read_text())
    assert meta["representation"] == torch_policy.representation.to_dict()
    assert (runs["onnx_a"] / "config.json").read_bytes() == (runs["a"] / "config.json").read_bytes()


def test_composed_ddim_onnxruntime_equals_torch(runs, capsys, tmp_path):
    args = ["--sampler", "ddim", "--steps", "6", "--n", "5", "--seed", "3", "--weights", "0.7,0.3", "--no-progress",
            "--device", "cpu"]
    code, cap = run_cli(["compose", str(runs["a"]), str(runs["b"]), "--out", str(tmp_path / "t.npz"), *args], capsys)
    assert code == 0, cap.err
    code, cap = run_cli(["compose", str(runs["onnx_a"]), str(runs["onnx_b"]), "--out", str(tmp_path / "o.npz"),
                         "--backend", "onnxruntime", *args], capsys)
    assert code == 0, cap.err
    a, b = load_trajectories(tmp_path / "t.npz"), load_trajectories(tmp_path / "o.npz")
    assert np.abs(a.q - b.q).max() <= 1e-4 and np.abs(a.q[:, -1] - a.q[:, 0]).max() > 1e-3
    assert b.meta["backend"] == "onnxruntime" and b.meta["batching"] == ["loop"]


def test_sample_ddim_onnxruntime_equals_torch(runs, capsys, tmp_path):
    args = ["--sampler", "ddim", "--steps", "4", "--n", "3", "--seed", "1", "--no-progress"]
    assert run_cli(["sample", str(runs["a"]), "--out", str(tmp_path / "t.npz"), *args], capsys)[0] == 0
    code, cap = run_cli(["sample", str(runs["onnx_a"]), "--out", str(tmp_path / "o.npz"), "--backend", "onnxruntime",
                         *args], capsys)
    assert code == 0, cap.err
    assert np.abs(load_trajectories(tmp_path / "t.npz").q - load_trajectories(tmp_path / "o.npz").q).max() <= 1e-4


def test_onnx_export_refusals_write_nothing(runs, capsys, tmp_path):
    bad = tmp_path / "bad_run"
    shutil.copytree(runs["a"], bad)
    config = json.loads((bad / "config.json").read_text())
    config["model"]["hidden"] *= 2  # the weights are the 32-wide network
    (bad / "config.json").write_text(json.dumps(config))
    out = tmp_path / "onnx_bad"
    code, cap = run_cli(["export", str(bad), "--format", "onnx", "--out", str(out)], capsys)
    assert code == 2 and "the weights were saved with" in cap.err and len(cap.err.strip().splitlines()) == 1
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    code, cap = run_cli(["export", str(runs["a"]), "--format", "onnx", "--out", str(runs["b"]), "--overwrite"], capsys)
    assert code == 2 and "not replacing it" in cap.err and (runs["b"] / "model.safetensors").is_file()
    code, cap = run_cli(["sample", str(runs["a"]), "--out", str(tmp_path / "s.npz"), "--backend", "onnxruntime",
                         "--n", "2", "--no-progress"], capsys)
    assert code == 2 and "is not an ONNX export" in cap.err
    code, cap = run_cli(["sample", str(runs["onnx_a"]), "--out", str(tmp_path / "s.npz"), "--backend", "onnxruntime",
                         "--precision", "bf16", "--n", "2", "--no-progress"], capsys)
    assert code == 2 and "fp32" in cap.err


def _copy_run(runs, tmp_path, name="run"):
    """A private copy of run a, so the export cache written into it is this test's alone."""
    return shutil.copytree(runs["a"], tmp_path / name, ignore=shutil.ignore_patterns("onnx-cache"))


def test_auto_exports_once_beside_the_weights_and_equals_torch(runs, capsys, tmp_path):
    from motioncomp.deploy.onnx_cache import CACHE_DIR, weights_digest

    run = _copy_run(runs, tmp_path)
    args = ["sample", str(run), "--sampler", "ddim", "--steps", "4", "--n", "3", "--seed", "1", "--no-progress",
            "--device", "cpu"]
    assert run_cli([*args, "--out", str(tmp_path / "t.npz"), "--backend", "torch", "--precision", "fp32"],
                   capsys)[0] == 0
    assert run_cli([*args, "--out", str(tmp_path / "a.npz")], capsys)[0] == 0  # --backend auto is the default
    cache = run / CACHE_DIR / weights_digest(run)
    assert sorted(p.name for p in (run / CACHE_DIR).iterdir()) == [cache.name] and (cache / "model.onnx").is_file()
    stamp = (cache / "model.onnx").stat().st_mtime_ns
    assert run_cli([*args, "--out", str(tmp_path / "b.npz")], capsys)[0] == 0
    assert (cache / "model.onnx").stat().st_mtime_ns == stamp  # the second call reuses the export
    a, b, t = (load_trajectories(tmp_path / f) for f in ("a.npz", "b.npz", "t.npz"))
    assert a.meta["backend"] == "onnxruntime" and a.meta["precision"] == "fp32" and "backend" not in t.meta
    assert np.array_equal(a.q, b.q) and np.abs(a.q - t.q).max() <= 1e-4
    assert a.meta["run_dir"] == t.meta["run_dir"]  # the run, not its cached export, is what the samples name


def test_auto_exports_again_for_new_weights_and_elsewhere_for_a_read_only_run(runs, tmp_path, monkeypatch):
    from motioncomp.commands.backends import settle_backend
    from motioncomp.deploy import onnx_cache
    from motioncomp.diffusion.checkpoint import WEIGHTS_FILE

    run = _copy_run(runs, tmp_path)
    cpu = torch.device("cpu")
    auto = lambda r: settle_backend("auto", [load_policy(r)], [r], cpu)[1][0].directory  # noqa: E731
    first = auto(run)
    shutil.copyfile(runs["b"] / WEIGHTS_FILE, run / WEIGHTS_FILE)  # "retrained": b's weights under a's config
    shutil.copyfile(runs["b"] / "config.json", run / "config.json")
    second = auto(run)
    assert first != second and first.parent == second.parent
    inputs = example_inputs(load_policy(run), 4)
    assert np.array_equal(OnnxPolicy(second).eps(*inputs), OnnxPolicy(runs["onnx_b"]).eps(*inputs))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(onnx_cache.os, "access", lambda path, mode: False)  # a run directory we may not write
    other = _copy_run(runs, tmp_path, "other")
    assert auto(other).is_relative_to(tmp_path / "cache") and not (other / onnx_cache.CACHE_DIR).exists()


@pytest.mark.parametrize("case", ["composition", "constraints", "mala", "bf16", "gpu"])
def test_auto_stays_with_torch_where_onnxruntime_does_not_win_or_cannot(runs, tmp_path, case):
    from motioncomp.commands.backends import settle_backend

    run = _copy_run(runs, tmp_path)
    dev = torch.device("cuda" if case == "gpu" else "cpu")
    kw = {"constrained": case == "constraints", "sampler": "mala" if case == "mala" else "ddpm",
          "precision": "bf16" if case == "bf16" else "fp32"}
    dirs = [run, runs["b"]] if case == "composition" else [run]
    experts = [load_policy(r) for r in dirs]
    backend, used, precision = settle_backend("auto", experts, dirs, dev, **kw)
    assert backend == "torch" and used == experts and precision == kw["precision"]
    assert not (run / "onnx-cache").exists()
    assert settle_backend("torch", experts[:1], dirs[:1], torch.device("cpu"))[0] == "torch"
