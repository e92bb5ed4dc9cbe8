"""Named model sizes with their training defaults.

- ``paper``: DiT-S (depth 12, hidden 384, 6 heads, patch 2), for a GPU.
- ``cpu``: the default, sized by measurement to meet issue 3's quality bar within 5 minutes of
  training on the 2-core CPU (see below).
- ``tiny``: for tests only (seconds to train, meaningless samples).

How ``cpu`` was chosen (AMD EPYC, 2 cores shared with other jobs, so timings are noisy): hidden
128, depth 4, 4 heads, patch 4 (16 tokens for L = 64), 1.29 M parameters, 26.9 MFLOP per
forward sample. ``bench_training``: ~1,100 samples/s with 2 threads in quiet windows (89 GFLOP/s,
~52% of a 172 GFLOP/s fp32 matmul measured in the same run), 570-700 samples/s with 1 thread
(~55% of its 94 GFLOP/s). B = 256 and hidden 192 measured no faster per sample (under load,
so inconclusive); bf16 autocast was 15% slower and ``torch.compile`` no
faster (after 55 s of compiling). At batch 128, 1500 steps (192k samples) take 175 s with 2
threads, and took 290-349 s end to end with 1 thread while the cores were shared. Quality at
1500 steps (``scripts/quality_bar.py``: MMD-FK of 400 DDPM samples at the 50 held-out q0 against
the held-out demos; paired floor; bar = floor + 0.2965): reach+x -0.0077 (floor -0.0084),
circle-yz -0.0075 (-0.0080), reach+x|reach+y -0.0037 (-0.0078) with modes 56% / 44%, no sample
outside the joint limits; DDIM with 20 or 10 steps also at the floor. An earlier 1500-step run
with a direct ε-model already met the MMD bar but not the mode shares (62.6%, see
``motioncomp.diffusion.eps_model``), so 1500 steps were kept and the parameterisation fixed.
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
