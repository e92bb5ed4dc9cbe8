"""``compose``: sample a weighted composition of diffusion policies."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro

from motioncomp.sampling.registry import COMPOSE_CHOICES

ComposeSampler = Literal[COMPOSE_CHOICES]  # the registered samplers plus interpolate-config


def compose(
    runs: Annotated[list[Path], tyro.conf.arg(metavar="RUN_DIR"), tyro.conf.Positional],
    out: Path,
    weights: Optional[str] = None,
    weights_from: Optional[Path] = None,
    mode: Literal["blend", "product"] = "blend",
    sampler: ComposeSampler = "ddpm",
    n: int = 100,
    obs: str = "home",
    seed: int = 0,
    steps: Optional[int] = None,
    eta: float = 0.0,
    ula_steps: Optional[int] = None,
    ula_step_scale: Optional[float] = None,
    ula_levels: Optional[str] = None,
    particles: Optional[int] = None,
    device: str = "auto",
    precision: Literal["fp32", "bf16"] = "fp32",
    progress: bool = True,
    overwrite: bool = False,
) -> None:
    """Sample N trajectories from a weighted composition of the policies in RUN_DIR... and save them.

    Args:
        runs: Two or more run directories written by `motioncomp train` (one also works).
        out: Output trajectory-set .npz; its meta records the composition.
        weights: Comma-separated weights, one per run (default: equal), e.g. 0.5,0.5 or 1,-0.5.
        weights_from: A FIT.json written by `motioncomp fit` for exactly these runs (content hashes checked).
        mode: blend (weights normalised to sum 1: p1^w1 p2^w2 ...) or product (weights as given; negative subtracts).
        sampler: ddpm, ddim, ula (annealed Langevin), uhmc (underdamped HMC), smc (Feynman-Kac corrected SMC),
            mala / hmc (Metropolis-adjusted; energy-parameterised policies only) or interpolate-config (baseline:
            joint-space average). docs/samplers.md compares them.
        n: Number of trajectories.
        obs: Initial states: home, data:DIR (DIR's held-out demonstrations), or FILE.npy.
        seed: Seed of the noise (and of the q0 subset for data:/FILE obs), as in `motioncomp sample`.
        steps: Reverse steps (default: all T for ddpm/ula/interpolate-config, 10 for ddim).
        eta: DDIM noise (0 = deterministic).
        ula_steps: MCMC steps K per level of ula, uhmc, smc, mala, hmc (ula default 10; the others' in docs/samplers.md).
        ula_step_scale: MCMC step size c in eta_t = c * beta_t (default 4).
        ula_levels: MCMC levels LO:HI (ula default: the less noisy half, 0:T/2-1; uhmc/smc: the lowest quarter).
        particles: smc only: particles per initial state (default 1; each output trajectory is drawn from its own q0's).
        device: auto, cpu, cuda, mps.
        precision: Network precision: fp32, or bf16 (autocast; ~1.5x faster on CPUs with AVX512-BF16).
        progress: Show a progress bar.
        overwrite: Replace an existing trajectory file (or dataset dir) at OUT.
    """
    from motioncomp.commands.checks import check_sampling

    check_sampling(out, n, seed, steps, overwrite, runs, device, obs, particles)
    from motioncomp.commands.workflows import compose_to_file, parse_levels, parse_numbers

    ula = {}
    if ula_steps is not None:
        ula["mcmc_steps"] = ula_steps
    if ula_step_scale is not None:
        ula["step_scale"] = ula_step_scale
    if ula_levels is not None:
        ula["levels"] = parse_levels(ula_levels)
    if particles is not None:
        ula["particles"] = particles
    ts = compose_to_file(runs, out, weights=None if weights is None else parse_numbers(weights, ",", "--weights"),
                         weights_from=weights_from, mode=mode, sampler=sampler, n=n, obs=obs, seed=seed, steps=steps, eta=eta, ula=ula,
                         device=device, progress=progress, precision=precision)
    print(f"wrote {len(ts)} composed trajectories ({ts.meta['spec']}, {sampler}) to {out}")


COMMANDS = {"compose": compose}
