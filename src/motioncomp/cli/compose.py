"""``compose`` and ``toy2d``: composition of diffusion policies, and the 2-D toy of the paper's Fig. 2."""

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
    device: str = "auto",
    precision: Literal["fp32", "bf16"] = "fp32",
    progress: bool = True,
) -> None:
    """Sample N trajectories from a weighted composition of the policies in RUN_DIR... and save them.

    Args:
        runs: Two or more run directories written by `motioncomp train` (one also works).
        out: Output trajectory-set .npz; its meta records the composition.
        weights: Comma-separated weights, one per run (default: equal), e.g. 0.5,0.5 or 1,-0.5.
        mode: blend (weights normalised to sum 1: p1^w1 p2^w2 ...) or product (weights as given; negative subtracts).
        sampler: ddpm, ddim, ula (annealed Langevin) or interpolate-config (baseline: joint-space average).
        n: Number of trajectories.
        obs: Initial states: home, data:DIR (DIR's held-out demonstrations), or FILE.npy.
        seed: Seed of the noise (and of the q0 subset for data:/FILE obs), as in `motioncomp sample`.
        steps: Reverse steps (default: all T for ddpm/ula/interpolate-config, 10 for ddim).
        eta: DDIM noise (0 = deterministic).
        ula_steps: ULA Langevin steps K per level (default 10).
        ula_step_scale: ULA step size c in eta_t = c * beta_t (default 4).
        ula_levels: ULA levels LO:HI that get Langevin steps (default: the less noisy half, 0:T/2-1).
        device: auto, cpu, cuda, mps.
        precision: Network precision: fp32, or bf16 (autocast; ~1.5x faster on CPUs with AVX512-BF16).
        progress: Show a progress bar.
    """
    from motioncomp.workflows import compose_to_file, parse_levels, parse_numbers

    ula = {}
    if ula_steps is not None:
        ula["mcmc_steps"] = ula_steps
    if ula_step_scale is not None:
        ula["step_scale"] = ula_step_scale
    if ula_levels is not None:
        ula["levels"] = parse_levels(ula_levels)
    ts = compose_to_file(runs, out, weights=None if weights is None else parse_numbers(weights, ",", "--weights"),
                         mode=mode, sampler=sampler, n=n, obs=obs, seed=seed, steps=steps, eta=eta, ula=ula,
                         device=device, progress=progress, precision=precision)
    print(f"wrote {len(ts)} composed trajectories ({ts.meta['spec']}, {sampler}) to {out}")


def toy2d(
    out: Path,
    weights: str = "1:1,2:1,1:2",
    sampler: Literal["ddpm", "ddim", "ula"] = "ddpm",
    analytic: bool = False,
    n: int = 1000,
    mode: Literal["blend", "product"] = "blend",
    stds: str = "1,1",
    seed: int = 0,
    progress: bool = True,
) -> None:
    """The 2-D toy (paper Fig. 2): compose the diffusion models of N((5,5), s1^2 I) and N((-5,-5), s2^2 I).

    Writes OUT/toy2d.png (the two experts, then each weighting), OUT/samples.npz and OUT/stats.json
    (mean and covariance of each weighting next to the exact product's).

    Args:
        out: Output directory.
        weights: Weightings w1:w2, comma-separated.
        sampler: ddpm, ddim or ula (annealed Langevin with its defaults).
        analytic: Use the exact denoisers instead of small MLPs trained on samples (a few seconds).
        n: Samples per panel.
        mode: blend (weights normalised) or product (as given).
        stds: The experts' standard deviations s1,s2.
        seed: Seed of training and sampling.
        progress: Show progress bars.
    """
    from motioncomp.errors import MotioncompError
    from motioncomp.experiments.toy2d import toy2d as run_toy2d
    from motioncomp.workflows import parse_numbers

    pairs = [parse_numbers(w, ":", "--weights") for w in weights.split(",")]
    if any(len(p) != 2 for p in pairs):
        raise MotioncompError(f"--weights must be pairs w1:w2 separated by commas, got '{weights}'")
    result = run_toy2d(pairs, sampler, analytic, n, out, seed, mode, parse_numbers(stds, ",", "--stds"), progress)
    for row in result["weightings"]:
        mean = ", ".join(f"{v:.2f}" for v in row["mean"])
        exact = ", ".join(f"{v:.2f}" for v in row["exact_mean"])
        var = ", ".join(f"{row['cov'][i][i]:.2f}" for i in range(2))
        evar = ", ".join(f"{row['exact_cov'][i][i]:.2f}" for i in range(2))
        print(f"w={row['weights']}: mean ({mean}) exact ({exact}); var ({var}) exact ({evar})")
    print(f"wrote {out}/toy2d.png, samples.npz, stats.json")


COMMANDS = {"compose": compose, "toy2d": toy2d}
