"""What a training run checks and records about its data and its run directory."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from motioncomp.diffusion.representation import kind_spec
from motioncomp.diffusion.train_config import RESUMABLE, TrainConfig
from motioncomp.robot.fr3 import DOF
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_text
from motioncomp.trajectories import TrajectorySet


def check_dataset(ts: TrajectorySet, patch: int, where: str) -> None:
    """One-line errors unless the set is (N >= 2, L+1, 7), L a multiple of the patch size, within the joint limits."""
    N, L1, dof = ts.q.shape
    if dof != DOF:
        raise MotioncompError(f"{where}: trajectories have {dof} joints, the FR3 has {DOF}")
    if N < 2:
        raise MotioncompError(f"{where}: need at least 2 trajectories to train, got {N}")
    if L1 < 2 or (L1 - 1) % patch:
        raise MotioncompError(f"{where}: horizon L = {L1 - 1} must be a positive multiple of the patch size {patch}")
    count, excess = ts.outside_limits()
    if count:
        raise MotioncompError(f"{where}: {count} of {N} trajectories leave the FR3's joint limits (by up to "
                              f"{excess:.3f} rad); training data must lie within them")


def dataset_info(ts: TrajectorySet, path: Path, c: TrainConfig, n_train: int, n_val: int) -> dict:
    """What config.json records about the training data (its metadata and a content hash)."""
    digest = hashlib.sha256(np.ascontiguousarray(ts.q, dtype=np.float64).tobytes()).hexdigest()
    return {"path": str(Path(path).resolve()), "sha256": digest, "n": len(ts), "n_train": n_train, "n_val": n_val,
            "val_fraction": c.val_fraction, "split_seed": c.split_seed, "meta": ts.meta}


# Train settings added after some runs were made, with the value those runs used.
LEGACY_TRAIN = {"representation": "delta_q"}


def check_resume(stored: dict, run_config: dict, run_dir: Path) -> None:
    """One-line error unless the stored run's config matches ``run_config`` (up to :data:`RESUMABLE` settings)."""
    reps = [c.get("representation", {}) for c in (stored, run_config)]
    old, new = (kind_spec(r.get("kind"), r.get("coeffs")) for r in reps)
    if old != new:
        raise MotioncompError(f"cannot resume {run_dir}: it uses the '{old}' representation, this run '{new}' "
                              f"(pass --representation {old})")
    for key in ("model", "schedule", "representation", "parameterisation"):
        if stored.get(key) != run_config[key]:
            raise MotioncompError(f"cannot resume {run_dir}: its {key} config differs from this one")
    if stored["dataset"]["sha256"] != run_config["dataset"]["sha256"]:
        raise MotioncompError(f"cannot resume {run_dir}: it was trained on different data ({stored['dataset']['path']})")
    for k, v in run_config["train"].items():
        was = stored["train"].get(k, LEGACY_TRAIN.get(k))
        # the representation was compared above by value: "bspline" meant 16 control points before 12 did
        if k not in RESUMABLE and k != "representation" and was != v:
            raise MotioncompError(f"cannot resume {run_dir}: train setting '{k}' was {was}, now {v}")


def truncate_log(path: Path, step: int) -> None:
    """Keep the log lines up to ``step`` (drops a half-written last line and steps after the save)."""
    if not path.exists():
        return
    keep = []
    for line in path.read_text().splitlines():
        try:
            if json.loads(line)["step"] <= step:
                keep.append(line)
        except (json.JSONDecodeError, KeyError, TypeError):
            continue
    atomic_write_text(path, "".join(l + "\n" for l in keep))
