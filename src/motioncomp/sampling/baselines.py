"""The ``interpolate-config`` baseline: blend independently sampled trajectories in joint space.

Each policy is sampled on its own from the same q0 (independent noise, drawn in turn from one
generator), decoded to joint trajectories, and the trajectories are averaged with the normalised
weights: q = Σ_i w_i q_i. The paper argues this fails for multi-modal policies (the average of
two modes is neither); composition by scores does not have that problem.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from motioncomp.sampling.compatibility import check_compatible
from motioncomp.sampling.composition import normalise_weights
from motioncomp.sampling.samplers import sample


def interpolate_config(policies: Sequence, weights: Sequence[float], q0: np.ndarray, *, generator: torch.Generator,
                       sampler: str = "ddpm", steps: int | None = None, eta: float = 0.0,
                       names: Sequence[str] | None = None, progress: bool = False, precision: str = "fp32") -> np.ndarray:
    """q (n, L+1, dof) = Σ_i w_i q_i with q_i sampled from policy i at q0 (n, dof); weights normalised to sum 1."""
    check_compatible(list(policies), names)
    w = normalise_weights(weights, "blend", len(policies))
    q0 = np.asarray(q0, dtype=np.float64)
    obs = torch.as_tensor(q0, dtype=torch.float32, device=getattr(policies[0], "device", "cpu"))
    q = None
    for p, wi in zip(policies, w):
        x = sample(p, q0.shape[0], obs=obs, sampler=sampler, steps=steps, eta=eta, generator=generator,
                   event_shape=p.event_shape, progress=progress, precision=precision)
        qi = p.representation.decode(x.detach().to("cpu", torch.float64).numpy(), q0)
        q = wi * qi if q is None else q + wi * qi
    return q
