"""Sizes of the reproduction: how many demonstrations, how long to train, how many samples.

- ``smoke``: tiny everything (the ``tiny`` model, a few dozen training steps, 8 evaluation
  states, 2 Langevin steps per level). Numbers are meaningless; it exercises every stage in
  about a minute and is what the test suite runs.
- ``quick``: the default, for a 2-core CPU. 250 demonstrations per policy as in the paper, the
  ``cpu`` model preset trained for ``QUICK_TRAINING`` steps (its own default is 1500), 100 held-out
  initial states per composition, a ``QUICK_LEVELS``-level sampling grid for the tables (50 for the
  few-shot and obstacle studies), a lighter annealed ULA (``QUICK_ULA``) and one sample per sampler in each video,
  320x240 tiles.
- ``paper``: the DiT-S ``paper`` model preset with long training and the samplers' full default
  settings, 250 evaluation states; meant for a GPU.

Every preset runs the same experiments; only sizes differ. Stage configs include every field
that changes an output, so switching presets in one output directory recomputes what differs.
The measurements behind the quick preset's sizes are in ``docs/presets.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from motioncomp.runtime.errors import MotioncompError

# Training steps per policy in the quick preset (docs/presets.md).
QUICK_TRAINING = 1400

# Annealed ULA options of the quick preset (docs/presets.md).
QUICK_ULA = {"mcmc_steps": 4}
QUICK_LEVELS = 10  # every table's MMD-FK inside its 50-level interval (docs/presets.md, "Levels")


@dataclass(frozen=True)
class ReproducePreset:
    """Everything that sizes one run of ``reproduce``."""

    name: str
    n_demos: int  # demonstrations per training dataset
    model_preset: str  # motioncomp.model.presets name
    train_steps: int
    n_eval: int  # held-out initial states = samples per composition
    batch_size: int | None = None  # None: the model preset's
    samplers: tuple[str, ...] = ("ddpm", "ula")
    sampling_steps: int | None = None  # levels of the reverse chain of the tables' compositions (None: all T)
    fewshot_steps: int | None = None  # levels of the few-shot study's samples and checks (None: sampling_steps)
    obstacle_steps: int | None = None  # levels of the obstacle study's samplers (None: sampling_steps)
    ula: dict = field(default_factory=dict)  # options for the ula sampler (empty: its defaults)
    table2_weights: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)
    mode_weights: tuple[float, float] = (0.5, 0.5)  # fig4/fig5 blend (multi-modal policy, circle)
    toy_n: int = 100  # samples per weighting in the 2-D toy
    n_boot: int = 200  # bootstrap replicates per MMD-FK
    video_samples: int = 2  # composed samples per sampler in each video
    video_size: tuple[int, int] = (240, 176)  # multiples of 8 (H.264 macro blocks)
    video_stride: int = 2  # render every k-th state
    videos_per_experiment: int | None = None  # None: one video per composed policy
    figure_paths: int = 40  # paths drawn per panel
    exec_paths: int = 20  # trajectories per set run in physics (executability)
    duration_paths: int | None = None  # trajectories per set timed (toppra) for the duration ratios; None: all
    obstacle_scenes: int = 50  # path scenes per setting of the obstacle study (its cost: docs/obstacles.md)
    family_scenes: int = 12  # shelf, field and wall scenes each, per setting
    clutter_scenes: int = 4  # clutter scenes per setting of the obstacle study
    obstacle_draws: int = 16  # raw draws per start: the scene filter, rejection's pool and the task's target
    gen_workers: int = 1  # processes for demonstration generation (output does not depend on it)
    seed: int = 0

    def levels(self, part: str = "tables") -> int | None:
        """Levels of the reverse chain of one part of the study (``tables``, ``fewshot`` or ``obstacles``): its own
        field when set, else ``sampling_steps``; None: all T."""
        own = {"tables": None, "fewshot": self.fewshot_steps, "obstacles": self.obstacle_steps}[part]
        return self.sampling_steps if own is None else own

    def to_dict(self) -> dict:
        """The preset's fields as a JSON-able dict."""
        return dataclasses.asdict(self)


PRESETS: dict[str, ReproducePreset] = {
    "smoke": ReproducePreset(
        "smoke", n_demos=16, model_preset="tiny", train_steps=30, n_eval=8, batch_size=16, sampling_steps=20,
        ula={"mcmc_steps": 2}, toy_n=100, n_boot=50, video_samples=1, video_size=(64, 48), video_stride=32,
        videos_per_experiment=1, figure_paths=8, exec_paths=4, duration_paths=4, obstacle_scenes=2, family_scenes=1,
        clutter_scenes=1,
        obstacle_draws=4,
    ),
    "quick": ReproducePreset(
        "quick", n_demos=250, model_preset="cpu", train_steps=QUICK_TRAINING, n_eval=100, sampling_steps=QUICK_LEVELS,
        fewshot_steps=50, obstacle_steps=50,
        ula=dict(QUICK_ULA), gen_workers=2, video_samples=1, video_size=(320, 240), video_stride=4,
    ),
    "paper": ReproducePreset(
        "paper", n_demos=250, model_preset="paper", train_steps=30_000, n_eval=250, toy_n=100, n_boot=500,
        video_samples=3, video_size=(320, 240), video_stride=1, gen_workers=4, exec_paths=50, obstacle_scenes=100,
        family_scenes=50, clutter_scenes=50,
    ),
}


# Samplers that need energy-parameterised policies; the study trains x0-parameterised ones.
ENERGY_ONLY = ("mala", "hmc")


def parse_samplers(text: str) -> tuple[str, ...]:
    """The comma-separated sampler names of ``reproduce --samplers``, checked against the registry."""
    from motioncomp.sampling.registry import SAMPLERS

    names = tuple(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    if not names:
        raise MotioncompError(f"--samplers needs at least one sampler name, got '{text}'")
    for n in names:
        if n not in SAMPLERS:
            raise MotioncompError(f"unknown sampler '{n}' for --samplers (valid: {', '.join(SAMPLERS)})")
        if n in ENERGY_ONLY:
            raise MotioncompError(f"--samplers {n} needs energy-parameterised policies; the study trains "
                                  f"x0-parameterised ones (use ddpm, ddim, ula, uhmc or smc)")
    return names


def get_preset(name: str, samplers: str | None = None, levels: int | None = None) -> ReproducePreset:
    """The preset called ``name``, with ``samplers`` (comma-separated) and ``levels`` (of every composition's reverse
    chain) instead of its own when given; a one-line error lists the valid names."""
    try:
        preset = PRESETS[name]
    except KeyError:
        raise MotioncompError(f"unknown reproduce preset '{name}' (valid: {', '.join(PRESETS)})") from None
    if samplers is not None:
        preset = dataclasses.replace(preset, samplers=parse_samplers(samplers))
    if levels is not None:
        from motioncomp.diffusion.schedule import ScheduleConfig  # the study's policies train on its default T

        T = ScheduleConfig().num_train_timesteps
        if isinstance(levels, bool) or not isinstance(levels, int) or not 1 <= levels <= T:
            raise MotioncompError(f"--levels must be a whole number from 1 to {T} (the policies' T), got {levels}")
        preset = dataclasses.replace(preset, sampling_steps=levels, fewshot_steps=levels, obstacle_steps=levels)
    return preset


def check_reproduce(out: Path, threads: int | None, device: str = "auto", samplers: str | None = None,
                    levels: int | None = None) -> None:
    """``motioncomp reproduce``: OUT is new, empty or an earlier reproduce output (which it updates); --samplers
    known, --levels a positive whole number."""
    from motioncomp.commands.checks import check_device_name
    from motioncomp.commands.outputs import STUDY, check_out
    from motioncomp.runtime.values import check_threads

    if samplers is not None:
        parse_samplers(samplers)
    get_preset("quick", None, levels)
    check_out(out, STUDY, reuse=True)
    check_threads(threads)
    check_device_name(device)
