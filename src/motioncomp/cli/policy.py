"""``train`` and ``sample``: diffusion policies from demonstration datasets."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro

from motioncomp.sampling.registry import SAMPLERS

SampleSampler = Literal[tuple(SAMPLERS)]  # every registered sampler (sampling/registry.py)


def train(
    data_dir: Annotated[Path, tyro.conf.arg(metavar="DATA_DIR"), tyro.conf.Positional],
    out: Path,
    preset: Literal["cpu", "paper", "tiny"] = "cpu",
    steps: Optional[int] = None,
    batch_size: Optional[int] = None,
    lr: Optional[float] = None,
    seed: int = 0,
    device: str = "auto",
    threads: Optional[int] = None,
    parameterisation: Literal["x0", "v", "direct", "energy"] = "x0",
    representation: str = "bspline",
    resume: bool = False,
    progress: bool = True,
    overwrite: bool = False,
) -> None:
    """Train a diffusion policy on DATA_DIR (a dataset dir or trajectory .npz) into the run dir OUT.

    Args:
        data_dir: Demonstrations, as written by `motioncomp generate`.
        out: Run directory: model.safetensors (EMA), config.json, train_state.pt, log.jsonl.
        preset: Model size and training defaults (cpu: the 2-core default; paper: DiT-S; tiny: tests).
        steps: Total optimisation steps (default: the preset's); with --resume, the new total.
        batch_size: Batch size (default: the preset's).
        lr: Peak learning rate (default: the preset's).
        seed: Seed of initialisation, batches and noise (0 to 2**32-1).
        device: auto (cuda, then mps, then cpu), cpu, cuda, cuda:1, mps.
        threads: CPU threads for torch (default: all cores; 1 is faster on a busy shared machine).
        parameterisation: How the DiT's output becomes ε: x0 (default: it predicts the clean trajectory), v, direct,
            or energy (a scalar energy whose gradient is the score; needed by the mala and hmc samplers; ~2x the
            training cost per step).
        representation: What the policy denoises: bspline (default: 12 clamped cubic B-spline control points per
            joint, pinned at q0, so samples are smooth; bspline:K for K), or delta_q (every joint displacement,
            the representation of checkpoints made before bspline). Policies compose only within one.
        resume: Continue the run in OUT from its last save (SIGTERM and Ctrl-C save the current step).
        progress: Show a progress bar.
        overwrite: Start OUT again if it already holds a run (its checkpoint and log are deleted).
    """
    from motioncomp.commands.checks import check_train

    check_train(data_dir, out, seed, steps, resume, overwrite, batch_size=batch_size, threads=threads, lr=lr,
                device=device)
    from motioncomp.diffusion.train import TrainConfig, train_policy

    config = TrainConfig(preset=preset, steps=steps, batch_size=batch_size, lr=lr, seed=seed, device=device,
                         threads=threads, parameterisation=parameterisation, representation=representation)
    summary = train_policy(data_dir, out, config, resume=resume, progress=progress, overwrite=overwrite)
    if summary.get("already_done"):
        print(f"{summary['run_dir']} is already at step {summary['step']}: nothing to train")
        return
    print(f"trained {summary['run_dir']}: step {summary['step']}, loss {summary['loss']:.4f}, "
          f"val loss {summary['val_loss']:.4f}, {summary['samples_per_s']:.0f} samples/s")


def sample(
    run_dir: Annotated[Path, tyro.conf.arg(metavar="RUN_DIR"), tyro.conf.Positional],
    out: Path,
    obs: str = "home",
    n: int = 100,
    sampler: SampleSampler = "ddpm",
    steps: Optional[int] = None,
    eta: float = 0.0,
    seed: int = 0,
    device: str = "auto",
    precision: Literal["fp32", "bf16"] = "fp32",
    progress: bool = True,
    overwrite: bool = False,
    scene: Optional[Path] = None,
    obstacle: Annotated[tuple[str, ...], tyro.conf.UseAppendAction] = (),
    table: Optional[float] = None,
    goal: Optional[str] = None,
    constraint_weight: float = 1.0,
) -> None:
    """Sample N trajectories from the policy in RUN_DIR and save them as a trajectory-set .npz.

    Args:
        run_dir: A run directory written by `motioncomp train`.
        out: Output .npz (q (N, L+1, 7) with q0 first, ee (N, L+1, 3), meta).
        obs: Initial states: home, data:DIR (DIR's held-out demonstrations), or FILE.npy ((m, 7) or (7,)).
        n: Number of trajectories.
        sampler: A registered sampler: ddpm (ancestral, all T steps by default), ddim (trailing spacing), ula, uhmc, ...
        steps: Number of reverse steps (default: all T for ddpm, 10 for ddim).
        eta: DDIM noise (0 = deterministic).
        seed: Seed of the sampler's noise (and of the q0 subset for data:/FILE obs).
        device: auto, cpu, cuda, mps.
        precision: Network precision: fp32, or bf16 (autocast; ~1.5x faster on CPUs with AVX512-BF16).
        progress: Show a progress bar.
        overwrite: Replace an existing trajectory file (or dataset dir) at OUT.
        scene: Scene file (docs/scenes.md): sample with its obstacles and table as constraints (docs/constraints.md).
        obstacle: An obstacle sphere:X,Y,Z,R or box:X,Y,Z,HX,HY,HZ (m, FR3 base frame; repeatable; adds to --scene).
        table: Height (m) of a table plane the arm must stay above (replaces the scene's).
        goal: End-effector goal x,y,z (m) for the last state.
        constraint_weight: Weight (>= 0) of every constraint in the composition (1: the guided x0 estimate itself).
    """
    from motioncomp.commands.checks import check_sampling

    check_sampling(out, n, seed, steps, overwrite, [run_dir], device, obs)
    from motioncomp.commands.scenes import constraint_request
    from motioncomp.commands.workflows import sample_to_file

    constraints = constraint_request(scene, obstacle, table, goal, constraint_weight)

    path = sample_to_file(run_dir, out, obs=obs, n=n, sampler=sampler, steps=steps, eta=eta, seed=seed,
                      device=device, progress=progress, precision=precision, constraints=constraints)
    print(f"wrote {n} samples to {path}")


COMMANDS = {"train": train, "sample": sample}
