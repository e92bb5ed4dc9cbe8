"""Two tiny trained policies for the explorer's tests (seconds to train, meaningless samples)."""

from pathlib import Path

import numpy as np
import pytest

from motioncomp.diffusion.train import TrainConfig, train_policy
from motioncomp.robot.fr3 import home_qpos
from motioncomp.trajectories import TrajectorySet, load_trajectories, save_trajectories

HORIZON = 16


def train_tiny_pair(root: Path) -> list[Path]:
    """Two tiny runs trained on opposite joint-space sweeps from near home; returns their run directories."""
    runs = []
    for i, sign in enumerate((1.0, -1.0)):
        rng = np.random.default_rng(i)
        q0 = home_qpos()[None] + 0.03 * rng.standard_normal((16, 7))
        s = np.linspace(0.0, 1.0, HORIZON + 1)[None, :, None]
        q = q0[:, None] + sign * 0.4 * s * np.array([1.0, 0.5, 0.0, 0.5, 0.0, 0.3, 0.0])
        data = root / f"data{i}"
        save_trajectories(data, TrajectorySet(q=q, meta={"robot": "fr3", "spec": f"sweep{'+-'[i]}", "dt": 0.05}))
        cfg = TrainConfig(preset="tiny", steps=12, batch_size=8, seed=i, device="cpu", ema_decay=0.5, warmup=2,
                          log_every=4, val_every=6, save_every=6)
        train_policy(data, root / f"run{i}", cfg, progress=False)
        runs.append(root / f"run{i}")
    return runs


@pytest.fixture(scope="module")
def tiny_runs(tmp_path_factory) -> list[Path]:
    """Module fixture: the two tiny runs of :func:`train_tiny_pair`."""
    return train_tiny_pair(tmp_path_factory.mktemp("explore_runs"))


def run_printed_command(argv: list[str], out: Path, capsys) -> TrajectorySet:
    """Run a printed ``motioncomp compose ...`` argv (split) in-process with ``--out`` replaced by ``out``; the set it wrote."""
    from motioncomp.cli.main import main

    argv = list(argv)
    argv[argv.index("--out") + 1] = str(out)
    try:
        main(argv[1:])
    except SystemExit as e:
        assert e.code in (0, None), capsys.readouterr().err
    return load_trajectories(out)
