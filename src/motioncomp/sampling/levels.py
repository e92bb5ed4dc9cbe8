"""The outer loop every sampler shares: the levels of the trailing grid, from noisiest to clean.

:func:`run_levels` walks the grid under ``torch.inference_mode`` with a progress bar, calls the sampler's
per-level step, checks the result is finite after each level (:meth:`StepContext.record`, no host sync on
an accelerator) and once more at the end. Each :class:`Level` says whether MCMC moves run there (``mcmc``:
t within the sampler's MCMC levels) and whether it is the last one (``final``: where a composition's ε is
divided by its weight sum, :meth:`StepContext.x0`). :func:`annealed` is the loop of the annealed samplers
(ddpm, ula, uhmc, mala, hmc): at MCMC levels the sampler's move, then the ancestral step, which reuses
the ε the move ended with when it returns one.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import torch
from tqdm.auto import tqdm

from motioncomp.sampling.steps import NoiseSource, StepContext, ddpm_step_from_eps, grid


class Level(NamedTuple):
    """One level of the grid: its index ``i`` (0 = noisiest), ``t``, the next level ``prev`` (-1 after the last),
    and whether MCMC moves run at it."""

    i: int
    t: int
    prev: int
    mcmc: bool

    @property
    def final(self) -> bool:
        """The last level (its step produces x0)."""
        return self.prev < 0

    def label(self, what: str | None = None) -> str:
        """``step i (t=...)`` (1-based), with ``what`` added: how NaN/inf errors name the level."""
        return f"step {self.i + 1} (t={self.t}{'' if what is None else ', ' + what})"


Step = Callable[[torch.Tensor, Level], torch.Tensor]
Move = Callable[[torch.Tensor, Level], "tuple[torch.Tensor, torch.Tensor | None]"]


def run_levels(ctx: StepContext, x: torch.Tensor, steps: int | None, step: Step,
               mcmc_levels: tuple[int, int] | None = None, progress: bool = False) -> torch.Tensor:
    """x after ``step(x, level)`` at every level of the trailing grid of ``steps`` levels (default all T).

    ``mcmc_levels`` (lo, hi) marks the levels lo <= t <= hi as MCMC levels (None: none). Raises a one-line
    error naming the first level whose result was NaN/inf.
    """
    lo, hi = mcmc_levels if mcmc_levels is not None else (0, -1)
    with torch.inference_mode():
        for i, (t, prev) in enumerate(tqdm(grid(ctx, steps), desc=ctx.sampler, disable=not progress, leave=False)):
            level = Level(i, t, prev, lo <= t <= hi)
            x = step(x, level)
            ctx.record(level.label(), x)
    ctx.check()
    return x


def annealed(ctx: StepContext, x: torch.Tensor, steps: int | None, noise: NoiseSource, move: Move | None = None,
             mcmc_levels: tuple[int, int] | None = None, what: str = "MCMC", progress: bool = False) -> torch.Tensor:
    """Annealed MCMC: at each MCMC level ``move(x, level) -> (x, ε at x or None)``, then the ancestral step.

    Without ``move`` (or MCMC levels) this is ancestral (DDPM) sampling. ``what`` names the move in errors.
    """
    def step(x: torch.Tensor, level: Level) -> torch.Tensor:
        eps = None
        if move is not None and level.mcmc:
            x, eps = move(x, level)
            ctx.record(level.label(what), x)
        return ddpm_step_from_eps(ctx, x, ctx.eps(x, level.t) if eps is None else eps, level.t, level.prev, noise)

    return run_levels(ctx, x, steps, step, mcmc_levels, progress)


def start(denoiser, x_T: torch.Tensor, obs, generator: torch.Generator, sampler: str, precision: str,
          context: type[StepContext] = StepContext) -> tuple[StepContext, NoiseSource]:
    """The per-run context (n = rows of x_T, on x_T's device) and the noise source every sampler begins with."""
    ctx = context(denoiser, obs, x_T.shape[0], x_T.device, sampler, precision)
    return ctx, NoiseSource(generator, x_T.device, x_T.dtype)
