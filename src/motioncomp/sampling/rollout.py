"""From sampled x0 to joint trajectories: decode, add end-effector paths, record provenance."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.registry import get_sampler
from motioncomp.sampling.samplers import sample
from motioncomp.trajectories import TrajectorySet


def to_trajectory_set(x: torch.Tensor, q0: np.ndarray, representation, meta: dict) -> TrajectorySet:
    """Decode x (N, L, dof) at q0 (N, dof) into q (N, L+1, dof) with q0 first, plus ee (N, L+1, 3) by FK."""
    x = x.detach().to("cpu", torch.float64).numpy()
    q0 = np.asarray(q0, dtype=np.float64)
    if x.ndim != 3 or q0.shape != (x.shape[0], x.shape[2]):
        raise MotioncompError(f"samples {x.shape} and q0 {q0.shape} do not match")
    if not np.isfinite(x).all():
        raise MotioncompError("samples contain NaN or inf")
    return TrajectorySet.from_joints(representation.decode(x, q0), meta=meta)


def sample_policy(policy, q0: np.ndarray, *, sampler: str = "ddpm", steps: int | None = None, seed: int = 0,
                  options: dict | None = None, progress: bool = False, meta: dict | None = None,
                  precision: str = "fp32", denoiser=None) -> TrajectorySet:
    """Draw one trajectory per row of q0 (n, dof) from ``policy``; reproducible for a given seed.

    The noise comes from ``torch.Generator().manual_seed(seed)`` on the CPU and the policy sees
    ``obs = torch.as_tensor(q0, dtype=torch.float32)``: a one-policy composition that does the same
    gives the same samples. ``options`` are the sampler's (the fields of its options dataclass); the metadata
    records them, resolved, under the sampler's name. Samplers that record statistics (ε-evaluations, ESS, acceptance) put them
    under ``sampler_stats`` in the metadata. ``denoiser`` (default: the policy) is what is sampled, e.g. the
    policy times constraints; the metadata is the policy's.
    """
    q0 = np.asarray(q0, dtype=np.float64)
    if q0.ndim != 2 or q0.shape[0] <= 0:
        raise MotioncompError(f"q0 must have shape (n > 0, dof), got {q0.shape}")
    options = dict(options or {})
    resolved = get_sampler(sampler).resolve(policy.schedule.T, options)
    generator = torch.Generator().manual_seed(seed)
    obs = torch.as_tensor(q0, dtype=torch.float32, device=policy.device)
    stats: dict = {}
    x = sample(policy if denoiser is None else denoiser, q0.shape[0], obs=obs, sampler=sampler, steps=steps,
               generator=generator,
               event_shape=policy.event_shape, device=policy.device, progress=progress, precision=precision,
               stats=stats, **options)
    data_meta = policy.config.get("dataset", {}).get("meta", {})
    info = {
        "kind": "samples", "sampler": sampler, "steps": steps, sampler: asdict(resolved), "seed": seed, "precision": precision,
        "n": int(q0.shape[0]),
        "robot": policy.config.get("robot"), "L": policy.signature["horizon"],
        "dt": data_meta.get("dt"), "spec": data_meta.get("spec"), "policy_step": policy.config.get("step"),
    }
    if stats:
        info["sampler_stats"] = stats
    info.update(meta or {})
    return to_trajectory_set(x, q0, policy.representation, info)
