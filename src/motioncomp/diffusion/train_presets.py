"""Named training presets: an architecture (:mod:`motioncomp.model.presets`) with its training defaults.

``TrainConfig.preset`` names one of these; ``None`` fields of a ``TrainConfig`` take the preset's
steps, batch size and learning rate. The ``cpu`` preset's 1500 steps at batch 128 train in about
5 minutes on the 2-core CPU (docs/measurements.md).
"""

from __future__ import annotations

from dataclasses import dataclass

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


TRAIN_PRESETS: dict[str, TrainPreset] = {
    "paper": TrainPreset("paper", MODEL_PRESETS["paper"], steps=100_000, batch_size=256, lr=1e-4),
    "cpu": TrainPreset("cpu", MODEL_PRESETS["cpu"], steps=1500, batch_size=128, lr=5e-4),
    "tiny": TrainPreset("tiny", MODEL_PRESETS["tiny"], steps=20, batch_size=16, lr=1e-3),
}


def get_train_preset(name: str) -> TrainPreset:
    """The training preset called ``name``; a one-line error lists the valid names."""
    try:
        return TRAIN_PRESETS[name]
    except KeyError:
        raise MotioncompError(f"unknown preset '{name}' (valid: {', '.join(TRAIN_PRESETS)})") from None
