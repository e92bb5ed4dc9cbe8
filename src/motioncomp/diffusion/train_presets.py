"""Named training presets: an architecture (:mod:`motioncomp.model.presets`) with its training defaults.

``TrainConfig.preset`` names one of these; ``None`` fields of a ``TrainConfig`` take the preset's
steps, batch size and learning rate. The ``cpu`` preset's 1500 steps at batch 128 train in about
5 minutes on the 2-core CPU (docs/measurements.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from motioncomp.diffusion.defaults import TRAIN_PRESET_DEFAULTS
from motioncomp.model.presets import MODEL_PRESETS, ModelPreset
from motioncomp.runtime.errors import MotioncompError


@dataclass(frozen=True)
class TrainPreset:
    """An architecture preset plus its training defaults."""

    name: str
    model: ModelPreset
    steps: int
    batch_size: int
    lr: float


# The values live in the torch-free motioncomp.diffusion.defaults, which the CLI reads.
TRAIN_PRESETS: dict[str, TrainPreset] = {
    name: TrainPreset(name, MODEL_PRESETS[name], steps=steps, batch_size=batch_size, lr=lr)
    for name, (steps, batch_size, lr) in TRAIN_PRESET_DEFAULTS.items()
}


def get_train_preset(name: str) -> TrainPreset:
    """The training preset called ``name``; a one-line error lists the valid names."""
    try:
        return TRAIN_PRESETS[name]
    except KeyError:
        raise MotioncompError(f"unknown preset '{name}' (valid: {', '.join(TRAIN_PRESETS)})") from None
