"""``train`` and ``sample``: diffusion policies from demonstration datasets."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro

from motioncomp.cli.constraint_flags import ConstraintFlags
from motioncomp.diffusion.defaults import (DEFAULT_KIND, DEFAULT_PARAMETERISATION, DEFAULT_TRAIN_PRESET,
                                           PARAMETERISATIONS, TRAIN_PRESET_DEFAULTS)
from motioncomp.runtime.precision_names import PRECISION_CHOICES
from motioncomp.sampling.registry import SAMPLERS, SamplerOptionSet

SampleSampler = Literal[tuple(SAMPLERS)]  # every registered sampler (sampling/registry.py)
TrainPreset = Literal[tuple(TRAIN_PRESET_DEFAULTS)]
Parameterisation = Literal[PARAMETERISATIONS]


def train(
    data_dir: Annotated[Path, tyro.conf.arg(metavar="DATA_DIR"), tyro.conf.Positional],
    out: Path,
    preset: TrainPreset = DEFAULT_TRAIN_PRESET,
    steps: Optional[int] = None,
    batch_size: Optional[int] = None,
    lr: Optional[float] = None,
    seed: int = 0,
    device: str = "auto",
    threads: Optional[int] = None,
    parameterisation: Parameterisation = DEFAULT_PARAMETERISATION,
    representation: str = DEFAULT_KIND,
    resume: bool = False,
    progress: bool = True,
    tensorboard: bool = True,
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
        threads: CPU threads for torch (default: OMP_NUM_THREADS if set, else the cores other processes leave free).
        parameterisation: How the DiT's output becomes ε: x0 (default: it predicts the clean trajectory), v, direct,
            or energy (a scalar energy whose gradient is the score; needed by the mala and hmc samplers; ~2x the
            training cost per step).
        representation: What the policy denoises: bspline (default: 12 clamped cubic B-spline control points per
            joint, pinned at q0, so samples are smooth; bspline:K for K), or delta_q (every joint displacement,
            the representation of checkpoints made before bspline). Policies compose only within one.
        resume: Continue the run in OUT from its last save (SIGTERM and Ctrl-C save the current step).
        progress: Show a progress bar.
        tensorboard: Write the training curves (loss, validation loss, lr, gradient norm, samples/s) as
            TensorBoard event files in OUT/tensorboard (tensorboard --logdir OUT).
        overwrite: Start OUT again if it already holds a run (its checkpoint and log are deleted).
    """
    from motioncomp.commands.checks import check_train
    from motioncomp.commands.outputs import hold_outputs

    hold_outputs([("--out", out)], lambda: check_train(data_dir, out, seed, steps, resume, overwrite,
                                                       batch_size=batch_size, threads=threads, lr=lr, device=device))
    from motioncomp.diffusion.train import TrainConfig, train_policy
    from motioncomp.runtime.threads import threads_for

    config = TrainConfig(preset=preset, steps=steps, batch_size=batch_size, lr=lr, seed=seed, device=device,
                         threads=threads, parameterisation=parameterisation, representation=representation)
    with threads_for(threads, progress):
        summary = train_policy(data_dir, out, config, resume=resume, progress=progress, overwrite=overwrite,
                               tensorboard=tensorboard)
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
    options: Annotated[SamplerOptionSet, tyro.conf.arg(name="")] = SamplerOptionSet(),
    seed: int = 0,
    device: str = "auto",
    threads: Optional[int] = None,
    precision: Literal[PRECISION_CHOICES] = PRECISION_CHOICES[0],
    progress: bool = True,
    overwrite: bool = False,
    backend: Literal["auto", "torch", "onnxruntime"] = "auto",
    constraints: Annotated[ConstraintFlags, tyro.conf.arg(name="")] = ConstraintFlags(),
) -> None:
    """Sample N trajectories from the policy in RUN_DIR and save them as a trajectory-set .npz.

    Every sampler's options are flags --SAMPLER.OPTION (the groups below); only those of --sampler may be set.

    Args:
        run_dir: A run directory written by `motioncomp train`.
        out: Output .npz (q (N, L+1, 7) with q0 first, ee (N, L+1, 3), meta).
        obs: Initial states: home, data:DIR (DIR's held-out demonstrations), or FILE.npy ((m, 7) or (7,)).
        n: Number of trajectories.
        sampler: A registered sampler: ddpm (ancestral, all T steps by default), ddim (trailing spacing), ula, uhmc, ...
        steps: Number of reverse steps (default: all T for ddpm, 10 for ddim); fewer levels: docs/samplers.md.
        options: The chosen sampler's options, --SAMPLER.OPTION (e.g. --ddim.eta 0.5, --ula.mcmc-steps 4,
            --uhmc.leapfrog 2); setting another sampler's is an error.
        seed: Seed of the sampler's noise (and of the q0 subset for data:/FILE obs).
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

    hold_outputs([("--out", out)], lambda: check_sampling(out, n, seed, steps, overwrite, [run_dir], device, obs,
                                                                      scene=constraints.scene))
    chosen = options.chosen(sampler)
    from motioncomp.commands.workflows import sample_to_file
    from motioncomp.runtime.threads import threads_for

    request = constraints.request()
    with threads_for(threads, progress):
        path = sample_to_file(run_dir, out, obs=obs, n=n, sampler=sampler, steps=steps, options=chosen, seed=seed,
                              device=device, progress=progress, precision=precision, backend=backend,
                              constraints=request)
    print(f"wrote {n} samples to {path}")


COMMANDS = {"train": train, "sample": sample}
