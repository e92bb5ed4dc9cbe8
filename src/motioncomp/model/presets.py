"""Named model sizes with their training defaults.

- ``paper``: DiT-S (depth 12, hidden 384, 6 heads), for a GPU.
- ``cpu``: the default, sized to meet the quality bar of issue 3 within 5 minutes of training on
  a 2-core CPU. MEASUREMENT: see ``CPU_PRESET_MEASUREMENT`` below.
- ``tiny``: for tests only (seconds to train, meaningless samples).
"""

from __future__ import annotations

from dataclasses import dataclass

from motioncomp.errors import MotioncompError
from motioncomp.model.dit import DiTConfig


@dataclass(frozen=True)
class Preset:
    """Model sizes (without horizon/dof, which come from the data) and training defaults."""

    name: str
    patch: int
    hidden: int
    depth: int
    heads: int
    steps: int
    batch_size: int
    lr: float
    mlp_ratio: float = 4.0

    def model_config(self, horizon: int, dof: int) -> DiTConfig:
        """The DiT sizes for trajectories of ``horizon`` future states of ``dof`` joints."""
        return DiTConfig(horizon=horizon, dof=dof, cond_dim=dof, patch=self.patch, hidden=self.hidden,
                         depth=self.depth, heads=self.heads, mlp_ratio=self.mlp_ratio)


CPU_PRESET_MEASUREMENT = """(filled in by measurement)"""

PRESETS: dict[str, Preset] = {
    "paper": Preset("paper", patch=2, hidden=384, depth=12, heads=6, steps=100_000, batch_size=256, lr=1e-4),
    "cpu": Preset("cpu", patch=4, hidden=128, depth=4, heads=4, steps=1500, batch_size=128, lr=5e-4),
    "tiny": Preset("tiny", patch=8, hidden=32, depth=1, heads=2, steps=20, batch_size=16, lr=1e-3),
}


def get_preset(name: str) -> Preset:
    """The preset called ``name``; a one-line error lists the valid names."""
    try:
        return PRESETS[name]
    except KeyError:
        raise MotioncompError(f"unknown preset '{name}' (valid: {', '.join(PRESETS)})") from None
