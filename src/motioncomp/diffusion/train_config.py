"""Training settings (:class:`TrainConfig`), which of them may change on resume, and the learning-rate schedule."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from motioncomp.data.split import DEFAULT_SPLIT_SEED, DEFAULT_VAL_FRACTION
from motioncomp.diffusion.defaults import DEFAULT_PARAMETERISATION, DEFAULT_TRAIN_PRESET
from motioncomp.diffusion.losses import default_loss
from motioncomp.diffusion.representation import DEFAULT_CLIP, DEFAULT_KIND, DEFAULT_SCALE
from motioncomp.diffusion.schedule import ScheduleConfig
from motioncomp.diffusion.train_presets import get_train_preset
from motioncomp.runtime.errors import MotioncompError

# Settings that may change on --resume; every other one must match the run being resumed.
RESUMABLE = ("steps", "device", "threads", "log_every", "val_every", "save_every")


@dataclass
class TrainConfig:
    """Training settings; ``None`` means the preset's default (:mod:`motioncomp.diffusion.train_presets`)."""

    preset: str = DEFAULT_TRAIN_PRESET
    steps: int | None = None
    batch_size: int | None = None
    lr: float | None = None
    weight_decay: float = 0.01
    warmup: int = 100
    ema_decay: float = 0.999
    grad_clip: float = 1.0
    val_fraction: float = DEFAULT_VAL_FRACTION
    split_seed: int = DEFAULT_SPLIT_SEED
    seed: int = 0
    device: str = "auto"
    threads: int | None = None  # CPU threads for torch (None: torch's default, all cores)
    log_every: int = 25
    val_every: int = 250
    save_every: int = 500
    parameterisation: str = DEFAULT_PARAMETERISATION  # how the DiT's output becomes ε (diffusion.eps_model)
    loss: str | None = None  # None: the parameterisation's (vclip for x0, v else); see diffusion.losses
    scale: float = DEFAULT_SCALE
    clip_range: float = DEFAULT_CLIP
    representation: str = DEFAULT_KIND  # delta_q, bspline or bspline:K; see motioncomp.diffusion.representation
    schedule: ScheduleConfig = field(default_factory=ScheduleConfig)

    def resolved(self) -> "TrainConfig":
        """A copy with the preset's defaults filled in, checked."""
        p = get_train_preset(self.preset)
        c = dataclasses.replace(self, steps=p.steps if self.steps is None else self.steps,
                                batch_size=p.batch_size if self.batch_size is None else self.batch_size,
                                lr=p.lr if self.lr is None else self.lr,
                                loss=default_loss(self.parameterisation) if self.loss is None else self.loss)
        if c.threads is not None and c.threads <= 0:
            raise MotioncompError(f"threads must be > 0, got {c.threads}")
        for name in ("steps", "batch_size", "log_every", "val_every", "save_every"):
            if getattr(c, name) <= 0:
                raise MotioncompError(f"{name.replace('_', '-')} must be > 0, got {getattr(c, name)}")
        if not c.lr > 0:
            raise MotioncompError(f"lr must be > 0, got {c.lr}")
        return c

    def to_dict(self) -> dict:
        """JSON-able settings, as recorded under ``train`` in config.json."""
        d = dataclasses.asdict(self)
        d["schedule"] = self.schedule.to_dict()
        return d


def lr_at(step: int, c: TrainConfig) -> float:
    """Linear warm-up over ``warmup`` steps, then cosine decay to 10% at ``steps``."""
    if step < c.warmup:
        return c.lr * (step + 1) / c.warmup
    progress = min(1.0, (step - c.warmup) / max(1, c.steps - c.warmup))
    return c.lr * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * progress)))
