"""The ``interpolate-config`` baseline: blend independently sampled trajectories in joint space.

Each policy of a blend :class:`~motioncomp.sampling.composition.Composition` is sampled on its
own from the same q0 (independent noise, drawn in turn from one generator), decoded to joint
trajectories, and the trajectories are averaged with the composition's normalised weights:
q = Σ_i w_i q_i. The paper argues this fails for multi-modal policies (the average of two modes is
neither); composition by scores does not have that problem.
"""

from __future__ import annotations

import numpy as np
import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.composition import Composition
from motioncomp.sampling.denoiser import denoiser_info
from motioncomp.sampling.samplers import sample


def interpolate_config(comp: Composition, q0: np.ndarray, *, generator: torch.Generator, sampler: str = "ddpm",
                       steps: int | None = None, options: dict | None = None, progress: bool = False,
                       precision: str = "fp32") -> np.ndarray:
    """q (n, L+1, dof) = Σ_i w_i q_i, q_i sampled from the i-th policy of the blend ``comp`` at q0 (n, dof) with
    ``sampler`` and its ``options``."""
    if comp.mode != "blend":
        raise MotioncompError("interpolate-config averages trajectories: it needs --mode blend")
    policies = comp.denoisers
    q0 = np.asarray(q0, dtype=np.float64)
    device = denoiser_info(policies[0]).device
    obs = torch.as_tensor(q0, dtype=torch.float32, device="cpu" if device is None else device)
    q = None
    for p, wi in zip(policies, comp.weights):
        x = sample(p, q0.shape[0], obs=obs, sampler=sampler, steps=steps, generator=generator,
                   event_shape=p.event_shape, progress=progress, precision=precision, **(options or {}))
        qi = p.representation.decode(x.detach().to("cpu", torch.float64).numpy(), q0)
        q = wi * qi if q is None else q + wi * qi
    return q
