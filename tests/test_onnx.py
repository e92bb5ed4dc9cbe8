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
