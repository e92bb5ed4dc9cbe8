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
