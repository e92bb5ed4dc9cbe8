"""From sampled x0 to joint trajectories: decode, add end-effector paths, record provenance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from motioncomp.errors import MotioncompError
from motioncomp.io import TrajectorySet


def to_trajectory_set(x: torch.Tensor, q0: np.ndarray, representation, meta: dict) -> TrajectorySet:
    """Decode x (N, L, dof) at q0 (N, dof) into q (N, L+1, dof) with q0 first, plus ee (N, L+1, 3) by FK."""
    from motioncomp.robot.kinematics import default_fk

    x = x.detach().to("cpu", torch.float64).numpy()
    q0 = np.asarray(q0, dtype=np.float64)
    if x.ndim != 3 or q0.shape != (x.shape[0], x.shape[2]):
        raise MotioncompError(f"samples {x.shape} and q0 {q0.shape} do not match")
    if not np.isfinite(x).all():
        raise MotioncompError("samples contain NaN or inf")
    q = representation.decode(x, q0)
    return TrajectorySet(q=q, ee=np.asarray(default_fk().ee(q), dtype=np.float64), meta=dict(meta))


def sample_policy(policy, q0: np.ndarray, *, sampler: str = "ddpm", steps: int | None = None, seed: int = 0,
                  eta: float = 0.0, progress: bool = False, meta: dict | None = None,
                  precision: str = "fp32") -> TrajectorySet:
    """Draw one trajectory per row of q0 (n, dof) from ``policy``; reproducible for a given seed.

    The noise comes from ``torch.Generator().manual_seed(seed)`` on the CPU and the policy sees
    ``obs = torch.as_tensor(q0, dtype=torch.float32)``: a one-policy composition that does the same
    gives the same samples.
    """
    from motioncomp.sampling.samplers import sample

    q0 = np.asarray(q0, dtype=np.float64)
    if q0.ndim != 2 or q0.shape[0] <= 0:
        raise MotioncompError(f"q0 must have shape (n > 0, dof), got {q0.shape}")
    generator = torch.Generator().manual_seed(seed)
    obs = torch.as_tensor(q0, dtype=torch.float32, device=policy.device)
    x = sample(policy, q0.shape[0], obs=obs, sampler=sampler, steps=steps, eta=eta, generator=generator,
               event_shape=policy.event_shape, device=policy.device, progress=progress, precision=precision)
    data_meta = policy.config.get("dataset", {}).get("meta", {})
    info = {
        "kind": "samples", "sampler": sampler, "steps": steps, "eta": eta, "seed": seed, "precision": precision,
        "n": int(q0.shape[0]),
        "robot": policy.config.get("robot"), "L": policy.event_shape[0],
        "dt": data_meta.get("dt"), "spec": data_meta.get("spec"), "policy_step": policy.config.get("step"),
    }
    info.update(meta or {})
    return to_trajectory_set(x, q0, policy.representation, info)


def sample_to_file(run_dir: Path, out: Path, *, obs: str = "home", n: int = 100, sampler: str = "ddpm",
                   steps: int | None = None, eta: float = 0.0, seed: int = 0, device: str = "auto",
                   progress: bool = True, precision: str = "fp32") -> Path:
    """``motioncomp sample``: load a run, resolve ``obs``, sample and save a trajectory set at ``out``."""
    from motioncomp.device import resolve_device
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.io import save_trajectories
    from motioncomp.sampling.obs import resolve_obs

    if n <= 0:
        raise MotioncompError(f"--n must be > 0, got {n}")
    if steps is not None and steps <= 0:
        raise MotioncompError(f"--steps must be > 0, got {steps}")
    q0 = resolve_obs(obs, n, seed)
    policy = load_policy(run_dir, resolve_device(device))
    ts = sample_policy(policy, q0, sampler=sampler, steps=steps, seed=seed, eta=eta, progress=progress,
                       precision=precision, meta={"run_dir": str(Path(run_dir).resolve()), "obs": obs})
    save_trajectories(Path(out), ts)
    return Path(out)
