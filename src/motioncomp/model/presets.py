"""Named DiT-1D architectures, as the size presets of facebookresearch/DiT's ``models.py``.

A preset fixes the network's sizes; horizon and dof come from the data. Training settings (steps,
batch size, learning rate) live in :mod:`motioncomp.diffusion.train_presets`.

- ``paper``: DiT-S/2 (depth 12, hidden 384, 6 heads, patch 2), for a GPU.
- ``cpu``: the default, 1.29 M parameters (hidden 128, depth 4, 4 heads, patch 4), sized for the
  2-core CPU (how it was chosen: docs/measurements.md).
- ``tiny``: for tests only (seconds to train, meaningless samples).
"""

from __future__ import annotations

from dataclasses import dataclass

from motioncomp.model.dit import DiTConfig
from motioncomp.runtime.errors import MotioncompError


@dataclass(frozen=True)
class ModelPreset:
    """DiT sizes without horizon/dof (which come from the data)."""

    name: str
    patch: int
    hidden: int
    depth: int
    heads: int
    mlp_ratio: float = 4.0

    def model_config(self, horizon: int, dof: int) -> DiTConfig:
        """The DiT sizes for trajectories of ``horizon`` future states of ``dof`` joints."""
        return DiTConfig(horizon=horizon, dof=dof, cond_dim=dof, patch=self.patch, hidden=self.hidden,
                         depth=self.depth, heads=self.heads, mlp_ratio=self.mlp_ratio)


MODEL_PRESETS: dict[str, ModelPreset] = {
    "paper": ModelPreset("paper", patch=2, hidden=384, depth=12, heads=6),
    "cpu": ModelPreset("cpu", patch=4, hidden=128, depth=4, heads=4),
    "tiny": ModelPreset("tiny", patch=4, hidden=32, depth=1, heads=2),
}


def get_model_preset(name: str) -> ModelPreset:
    """The architecture preset called ``name``; a one-line error lists the valid names."""
    try:
        return MODEL_PRESETS[name]
    except KeyError:
        raise MotioncompError(f"unknown model preset '{name}' (valid: {', '.join(MODEL_PRESETS)})") from None
