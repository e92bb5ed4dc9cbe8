"""`motioncomp train` / `sample` end to end, initial states, sampling determinism and range, bad input."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from motioncomp.cli.main import main
from motioncomp.data.split import split_indices
from motioncomp.robot.fr3 import home_qpos, joint_limits
from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.obs import resolve_obs
from motioncomp.trajectories import load_trajectories


def cli(*args: str) -> None:
    main([str(a) for a in args])


def cli_error(capsys, *args: str) -> str:
    """Run the CLI expecting a one-line error (exit 2); return it."""
    with pytest.raises(SystemExit) as e:
        cli(*args)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("motioncomp: error: ") and "\n" not in err and "Traceback" not in err
    return err


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[Path, Path]:
    """generate (10 reach+x demos) -> train (tiny preset, a few steps, one thread)."""
    root = tmp_path_factory.mktemp("e2e")
    cli("generate", "--primitive", "reach+x", "--n", 10, "--seed", 0, "--out", root / "data", "--no-progress")
    cli("train", root / "data", "--out", root / "run", "--preset", "tiny", "--steps", 6, "--threads", 1,
        "--device", "auto", "--no-progress")
    return root / "data", root / "run"


def test_generate_train_sample_evaluate(trained, tmp_path, capsys):
    data, run = trained
    assert (run / "model.safetensors").is_file() and (run / "train_state.pt").is_file()
    out = tmp_path / "samples.npz"
    cli("sample", run, "--n", 4, "--obs", f"data:{data}", "--sampler", "ddpm", "--seed", 3, "--out", out,
        "--device", "cpu", "--no-progress")
    s = load_trajectories(out)
    demos = load_trajectories(data)
    _, val = split_indices(len(demos))
    assert s.q.shape == (4, 65, 7) and s.ee.shape == (4, 65, 3)
    # q0 first, from the held-out demonstrations (cycled), and ee = FK(q)
    np.testing.assert_array_equal(s.q[:, 0], demos.q0[val][np.arange(4) % len(val)])
    from motioncomp.robot.kinematics import default_fk

    np.testing.assert_allclose(s.ee, default_fk().ee(s.q), atol=1e-9)
    assert s.meta["sampler"] == "ddpm" and s.meta["seed"] == 3 and s.meta["run_dir"] == str(run.resolve())
    capsys.readouterr()
    cli("evaluate", out, data)
    assert "MMD" in capsys.readouterr().out


def test_sampling_is_deterministic_and_in_range(trained, tmp_path):
    _, run = trained
    paths = {}
    for name, sampler, seed in (("a", "ddpm", 0), ("b", "ddpm", 0), ("c", "ddpm", 1), ("d", "ddim", 0)):
        paths[name] = tmp_path / f"{name}.npz"
        cli("sample", run, "--n", 6, "--obs", "home", "--sampler", sampler, "--seed", seed, "--out", paths[name],
            "--no-progress")
    q = {k: load_trajectories(p).q for k, p in paths.items()}
    assert np.array_equal(q["a"], q["b"])
    assert not np.allclose(q["a"], q["c"])
    assert not np.allclose(q["a"], q["d"])
    from motioncomp.diffusion.checkpoint import load_policy

    rep = load_policy(run).representation
    for v in q.values():
        np.testing.assert_allclose(v[:, 0], np.tile(home_qpos(), (6, 1)))
        # the last step returns the clipped x0 estimate: every sample stays within the clip range of q0
        assert np.abs(v[:, 1:] - v[:, :1]).max() <= rep.clip_range * rep.scale + 1e-5


def test_resolve_obs_forms(trained, tmp_path):
    data, _ = trained
    demos = load_trajectories(data)
    _, val = split_indices(len(demos))
    np.testing.assert_array_equal(resolve_obs("home", 3), np.tile(home_qpos(), (3, 1)))
    np.testing.assert_array_equal(resolve_obs(f"data:{data}", len(val)), demos.q0[val])
    sub = resolve_obs(f"data:{data}", 1, seed=0)
    assert sub.shape == (1, 7) and any(np.array_equal(sub[0], q) for q in demos.q0[val])
    np.save(tmp_path / "one.npy", home_qpos())
    assert resolve_obs(str(tmp_path / "one.npy"), 2).shape == (2, 7)
    np.save(tmp_path / "many.npy", demos.q0[:5])
    np.testing.assert_array_equal(resolve_obs(str(tmp_path / "many.npy"), 5), demos.q0[:5])
    bad = [("nowhere", "unknown --obs"), (str(tmp_path / "missing.npy"), "not found")]
    np.save(tmp_path / "shape.npy", np.zeros((3, 6)))
    bad.append((str(tmp_path / "shape.npy"), "shape"))
    np.save(tmp_path / "limits.npy", joint_limits()[1] + 0.5)
    bad.append((str(tmp_path / "limits.npy"), "joint limits"))
    for spec, match in bad:
        with pytest.raises(MotioncompError, match=match):
            resolve_obs(spec, 2)
    with pytest.raises(MotioncompError, match="> 0"):
        resolve_obs("home", 0)


def test_cli_errors_are_one_line(trained, tmp_path, capsys):
    data, run = trained
    out = tmp_path / "s.npz"
    assert "--n must be > 0" in cli_error(capsys, "sample", run, "--n", 0, "--out", out)
    assert "no run directory" in cli_error(capsys, "sample", tmp_path / "nope", "--out", out)
    broken = tmp_path / "broken"
    shutil.copytree(run, broken)
    (broken / "model.safetensors").write_bytes(b"\x00" * 100)
    assert "corrupt weights" in cli_error(capsys, "sample", broken, "--out", out)
    assert "already holds a run" in cli_error(capsys, "train", data, "--out", run, "--preset", "tiny")
    assert "no trajectory set" in cli_error(capsys, "train", tmp_path / "nodata", "--out", tmp_path / "r")
    assert "unknown --obs" in cli_error(capsys, "sample", run, "--obs", "bogus", "--out", out)


@pytest.mark.parametrize("argv,message", [
    (["train", "{tmp}", "--out", "{tmp}_r", "--seed", "-1"], "--seed"),
    (["train", "{tmp}", "--out", "{tmp}_r", "--preset", "huge"], "--preset"),
    (["sample", "{tmp}", "--out", "x.npz", "--n", "0"], "--n"),
    (["sample", "{tmp}", "--out", "x.npz", "--sampler", "ula", "--ula.step-scale", "-1"], "ula step_scale"),
    (["compose", "{tmp}", "--out", "x.npz", "--sampler", "smc", "--smc.particles", "0"], "smc particles"),
])
def test_no_torch_before_the_argument_checks(tmp_path, argv, message):
    """Defaults, choices and sampler options come from torch-free modules: a bad argument costs no torch import."""
    code = (f"import sys\nfrom motioncomp.cli.main import main\ntry:\n    main({[a.format(tmp=tmp_path) for a in argv]!r})\n"
            "except SystemExit as e:\n    assert e.code == 2, e.code\nassert 'torch' not in sys.modules, 'torch imported'\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert message in done.stderr
