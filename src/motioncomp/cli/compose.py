"""``compose``: sample a weighted composition of diffusion policies."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro

from motioncomp.cli.constraint_flags import ConstraintFlags
from motioncomp.runtime.precision_names import PRECISION_CHOICES
from motioncomp.sampling.registry import COMPOSE_CHOICES, SamplerOptionSet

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
    options: Annotated[SamplerOptionSet, tyro.conf.arg(name="")] = SamplerOptionSet(),
    device: str = "auto",
    threads: Optional[int] = None,
    precision: Literal[PRECISION_CHOICES] = PRECISION_CHOICES[0],
    progress: bool = True,
    overwrite: bool = False,
    backend: Literal["auto", "torch", "onnxruntime"] = "auto",
    constraints: Annotated[ConstraintFlags, tyro.conf.arg(name="")] = ConstraintFlags(),
) -> None:
    """Sample N trajectories from a weighted composition of the policies in RUN_DIR... and save them.

    Every sampler's options are flags --SAMPLER.OPTION (the groups below); only those of --sampler may be set.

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
        steps: Reverse steps (default: all T for ddpm/ula/interpolate-config, 10 for ddim). Fewer levels, e.g.
            --sampler ddpm --steps 10: measured by `motioncomp bench --levels` (docs/samplers.md, "Fewer levels").
        options: The chosen sampler's options, --SAMPLER.OPTION (e.g. --ula.mcmc-steps 4, --smc.particles 8,
            --ddim.eta 0.5); setting another sampler's is an error.
        device: auto, cpu, cuda, mps.
        threads: CPU threads for torch (default: OMP_NUM_THREADS if set, else the cores other processes leave free).
        precision: Network precision: auto (default: bf16 where the CPU/GPU computes it natively and a quick
            check finds it faster, else fp32), fp32, or bf16 (autocast; several times slower without native bf16).
        progress: Show a progress bar.
        overwrite: Replace an existing trajectory file (or dataset dir) at OUT.
        backend: auto (default: ONNX Runtime where it is faster: one policy on the CPU in fp32, no constraints,
            no mala/hmc; exported once into RUN_DIR/onnx-cache, keyed on the weights' hash; else torch), torch, or
            onnxruntime (CPU, fp32): then each RUN_DIR is an ONNX export (`export RUN --format onnx`).
        constraints: --scene, --obstacle, --table, --goal, --constraint-weight, --self-collision (docs/constraints.md).
    """
    from motioncomp.commands.checks import check_sampling
    from motioncomp.commands.outputs import hold_outputs

    chosen = options.chosen(sampler)
    hold_outputs([("--out", out)], lambda: check_sampling(out, n, seed, steps, overwrite, runs, device, obs, weights_from,
                                                          chosen.get("particles"), constraints.scene))
    from motioncomp.commands.workflows import compose_to_file
    from motioncomp.runtime.values import parse_numbers
    from motioncomp.runtime.threads import threads_for

    request = constraints.request()
    with threads_for(threads, progress):
        ts = compose_to_file(runs, out, weights=None if weights is None else parse_numbers(weights, ",", "--weights"),
                             weights_from=weights_from, mode=mode, sampler=sampler, n=n, obs=obs, seed=seed,
                             steps=steps, options=chosen, device=device, progress=progress, precision=precision,
                             backend=backend, constraints=request)
    print(f"wrote {len(ts)} composed trajectories ({ts.meta['spec']}, {sampler}) to {out}")


COMMANDS = {"compose": compose}
