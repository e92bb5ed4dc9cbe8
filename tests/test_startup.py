"""Start-up: a command imports only what it uses; diffusers (which pulls in ``torch._dynamo``, seconds) and
scipy.interpolate stay out of the CLI and of a sampling command's whole run.

Checked in a fresh interpreter through ``sys.modules``, so an import that a third module makes is caught too.
Timings are in BENCHMARKS.md ("Start-up"); these tests assert what is imported, not how long it takes.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

# Modules whose import costs seconds and which no sampling command needs.
HEAVY = ("diffusers", "torch._dynamo", "scipy.interpolate", "scipy.optimize", "scipy.cluster", "scipy.spatial")


def _loaded_after(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; the HEAVY modules, and whether torch, loaded by then."""
    probe = (f"{code}\nimport json, sys\n"
             f"print(json.dumps({{'heavy': [m for m in {HEAVY!r} if m in sys.modules], "
             "'torch': 'torch' in sys.modules}))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_cli_and_the_sampling_modules_import_no_diffusers_dynamo_or_scipy_interpolate():
    loaded = _loaded_after(
        "from motioncomp.cli.main import collect_commands\n"
        "collect_commands()\n"
        "import motioncomp.sampling.composition, motioncomp.diffusion.checkpoint, motioncomp.diffusion.policy\n"
        "import motioncomp.explore.engine, motioncomp.explore.server  # what an explorer start imports\n"
        "from motioncomp.diffusion.schedule import Schedule\n"
        "from motioncomp.diffusion.bases import bspline_basis\n"
        "Schedule(), bspline_basis(64, 12)")
    assert loaded["heavy"] == []


def test_importing_the_precision_module_imports_no_torch():
    assert _loaded_after("import motioncomp.runtime.precision") == {"heavy": [], "torch": False}


@pytest.mark.slow
def test_a_whole_sample_and_compose_run_imports_no_diffusers_dynamo_or_scipy_interpolate(tmp_path):
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.robot.fr3 import home_qpos
    from motioncomp.trajectories import TrajectorySet, save_trajectories

    rng = np.random.default_rng(0)
    q0 = home_qpos()[None] + 0.05 * rng.standard_normal((16, 7))
    s = np.linspace(0, 1, 17)[None, :, None]
    q = q0[:, None] + 0.3 * rng.standard_normal((16, 1, 7)) * np.sin(np.pi * s / 2)
    save_trajectories(tmp_path / "data", TrajectorySet(q=q, meta={"robot": "fr3", "spec": "synthetic", "dt": 0.05}))
    cfg = TrainConfig(preset="tiny", steps=4, batch_size=8, seed=0, device="cpu", warmup=1, log_every=2,
                      val_every=2, save_every=2)
    train_policy(tmp_path / "data", tmp_path / "run", cfg, progress=False)
    run, out = tmp_path / "run", tmp_path
    loaded = _loaded_after(
        "from motioncomp.cli.main import main\n"
        f"for argv in (['sample', '{run}', '--n', '1', '--steps', '1', '--out', '{out}/s.npz', '--no-progress'],\n"
        f"             ['compose', '{run}', '{run}', '--n', '1', '--steps', '1', '--out', '{out}/c.npz',\n"
        "              '--no-progress']):\n"
        "    try:\n"
        "        main(argv)\n"
        "    except SystemExit as e:\n"
        "        assert not e.code, e.code")
    assert (out / "s.npz").exists() and (out / "c.npz").exists()
    assert loaded == {"heavy": [], "torch": True}


def _bytes(model) -> bytes:
    import mujoco

    buffer = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return buffer.tobytes()


def test_the_compiled_fr3_is_cached_as_the_same_model_and_a_damaged_cache_is_replaced(tmp_path, monkeypatch):
    import mujoco

    from motioncomp.robot import fr3

    monkeypatch.setenv("MOTIONCOMP_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)  # MuJoCo logs a damaged file's warning to ./MUJOCO_LOG.TXT unless we catch it
    compiled = fr3._load(fr3.MODEL_ENTRY)  # straight from the XML
    first = fr3._model(fr3.MODEL_ENTRY)  # compiles and writes the cache
    (path,) = (tmp_path / "cache").glob("*.mjb")
    assert path == fr3._compiled_path(fr3.MODEL_ENTRY) and path.read_bytes() == _bytes(compiled)
    written = path.stat().st_mtime_ns
    cached = fr3._model(fr3.MODEL_ENTRY)  # read back, not compiled and rewritten
    assert path.stat().st_mtime_ns == written
    assert _bytes(first) == _bytes(cached) == _bytes(compiled)
    assert np.array_equal(cached.key(fr3.HOME_KEY).qpos, compiled.key(fr3.HOME_KEY).qpos)
    stale = path.with_name(f"{fr3.ROBOT_NAME}-{fr3.MODEL_ENTRY}-0123456789abcdef0123.mjb")
    stale.write_bytes(b"another MuJoCo's compilation")
    path.write_bytes(b"not a model")
    assert _bytes(fr3._model(fr3.MODEL_ENTRY)) == _bytes(compiled) and path.read_bytes() == _bytes(compiled)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists() and mujoco.get_mju_user_warning() is None
    assert not stale.exists()  # a rewrite removes the entry's other compilations
    assert fr3._compiled_path(fr3.SCENE_ENTRY) != path  # the key names the entry


def test_the_model_cache_can_be_switched_off(tmp_path, monkeypatch):
    from motioncomp.robot import fr3

    monkeypatch.setenv("MOTIONCOMP_CACHE_DIR", "off")
    assert fr3.cache_dir() is None and fr3._compiled_path(fr3.MODEL_ENTRY) is None
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("MOTIONCOMP_CACHE_DIR")
    assert fr3.cache_dir() == tmp_path / "motioncomp"
