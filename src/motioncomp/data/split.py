"""The one train/validation split of a dataset, shared by training and by ``--obs data:DIR``."""

from __future__ import annotations

import numpy as np

from motioncomp.runtime.errors import MotioncompError

DEFAULT_VAL_FRACTION = 0.2
DEFAULT_SPLIT_SEED = 0


def split_indices(n: int, val_fraction: float = DEFAULT_VAL_FRACTION, seed: int = DEFAULT_SPLIT_SEED) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic (train_idx, val_idx), each sorted; at least one of each when n >= 2 and 0 < val_fraction."""
    if n < 1:
        raise MotioncompError(f"cannot split a dataset of {n} trajectories")
    if not 0.0 <= val_fraction < 1.0:
        raise MotioncompError(f"val_fraction must be in [0, 1), got {val_fraction}")
    n_val = int(round(n * val_fraction))
    if val_fraction > 0 and n >= 2:
        n_val = min(max(n_val, 1), n - 1)
    perm = np.random.default_rng(seed).permutation(n)
    return np.sort(perm[n_val:]), np.sort(perm[:n_val])
