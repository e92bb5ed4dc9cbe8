"""The defaults of training and checkpoints, torch-free: what the CLI shows and checks before torch is imported.

:mod:`motioncomp.diffusion.eps_model`, :mod:`~motioncomp.diffusion.representation`,
:mod:`~motioncomp.diffusion.train_presets` and :mod:`~motioncomp.diffusion.train_config` take their defaults from
here, and so does ``motioncomp train``; what each setting means is documented in those modules.
"""

from __future__ import annotations

# How the DiT's output becomes ε (diffusion.eps_model).
PARAMETERISATIONS = ("x0", "v", "direct", "energy")
DEFAULT_PARAMETERISATION = "x0"  # what new runs train (TrainConfig) and EpsModel builds by default
LEGACY_PARAMETERISATION = "direct"  # what a config.json without the field was trained with

# What a policy denoises (diffusion.representation).
KIND = "delta_q"  # the kind of checkpoints written before the others existed
DEFAULT_KIND = "bspline"  # what new checkpoints use

# Training presets: name -> (steps, batch size, peak learning rate); the architecture of each is
# motioncomp.model.presets.MODEL_PRESETS[name] (diffusion.train_presets).
TRAIN_PRESET_DEFAULTS: dict[str, tuple[int, int, float]] = {
    "paper": (100_000, 256, 1e-4),
    "cpu": (1500, 128, 5e-4),
    "tiny": (20, 16, 1e-3),
}
DEFAULT_TRAIN_PRESET = "cpu"
