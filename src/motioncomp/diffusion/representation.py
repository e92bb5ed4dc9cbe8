"""The coordinate system that every policy of a family shares: what the model sees and predicts.

Trajectories are modelled as joint displacements from the initial state, x_t = (q_t - q0) / scale
for t = 1..L, with ONE fixed constant ``scale`` (radians per unit) for all joints and all
policies. Displacements rather than absolute angles, because the motions are defined relative to
the start, so the model learns the primitive and not the start distribution; one constant rather
than per-dataset statistics, because composition adds the ε of several policies in one space,
which only means something when their x coordinates coincide.

``DEFAULT_SCALE`` = 0.25 rad gives x unit RMS on the largest generated motions. The sampler
clips its x0 estimate to ±``clip_range`` (units of x); ``DEFAULT_CLIP`` = 8 (±2 rad about q0)
holds the largest displacement in the data with a margin and bounds a runaway sample. How both
were chosen: docs/core-measurements.md.

The conditioning input is (q0 - q_home) / ``obs_scale``: centred on the robot's ``home``
keyframe with a fixed 0.25 rad unit. It depends only on the robot, so every policy of a family
gets the same ``cond`` for the same q0, and unlike a joint-limit scaling (where the start region
spans ±0.05) it gives the model inputs of order one (std 0.2-0.9 over the start region).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from motioncomp.errors import MotioncompError

KIND = "delta_q"
DEFAULT_SCALE = 0.25  # rad per unit of x
DEFAULT_CLIP = 8.0  # units of x
DEFAULT_OBS_SCALE = 0.25  # rad per unit of cond


@dataclass(frozen=True)
class Representation:
    """Δq / scale for the trajectory, (q0 - q_home) / obs_scale for the conditioning; see the module docstring."""

    obs_center: tuple[float, ...]
    scale: float = DEFAULT_SCALE
    clip_range: float = DEFAULT_CLIP
    obs_scale: float = DEFAULT_OBS_SCALE
    kind: str = KIND

    def __post_init__(self):
        if self.kind != KIND:
            raise MotioncompError(f"unknown representation '{self.kind}' (valid: {KIND})")
        if not (self.scale > 0 and self.clip_range > 0 and self.obs_scale > 0):
            raise MotioncompError(
                f"representation scale, clip_range and obs_scale must be > 0, got {self.scale}, {self.clip_range}, {self.obs_scale}")
        if len(self.obs_center) == 0 or not all(np.isfinite(self.obs_center)):
            raise MotioncompError("representation obs_center must be a non-empty list of finite numbers")

    @classmethod
    def for_robot(cls, scale: float = DEFAULT_SCALE, clip_range: float = DEFAULT_CLIP,
                  obs_scale: float = DEFAULT_OBS_SCALE) -> "Representation":
        """The FR3's representation (centre from the menagerie ``home`` keyframe)."""
        from motioncomp.robot.fr3 import home_qpos

        return cls(tuple(map(float, home_qpos())), float(scale), float(clip_range), float(obs_scale))

    @property
    def dof(self) -> int:
        return len(self.obs_center)

    def encode(self, q):
        """q (N, L+1, dof) with q0 first -> x (N, L, dof). Works on numpy arrays and tensors."""
        if q.ndim != 3 or q.shape[-1] != self.dof or q.shape[1] < 2:
            raise MotioncompError(f"trajectories must have shape (N, L+1, {self.dof}), got {tuple(q.shape)}")
        return (q[:, 1:] - q[:, :1]) / self.scale

    def decode(self, x, q0):
        """x (N, L, dof) and q0 (N, dof) -> q (N, L+1, dof). numpy in -> numpy out, tensors -> tensors."""
        if isinstance(x, torch.Tensor):
            q0 = torch.as_tensor(q0, dtype=x.dtype, device=x.device)
            return torch.cat([q0[:, None], q0[:, None] + x * self.scale], dim=1)
        x = np.asarray(x, dtype=np.float64)
        q0 = np.asarray(q0, dtype=np.float64)
        return np.concatenate([q0[:, None], q0[:, None] + x * self.scale], axis=1)

    def normalise_obs(self, q0):
        """q0 (..., dof) in radians -> the model's conditioning (q0 - q_home) / obs_scale."""
        if isinstance(q0, torch.Tensor):
            center = torch.tensor(self.obs_center, dtype=q0.dtype, device=q0.device)
        else:
            center = np.asarray(self.obs_center)
        return (q0 - center) / self.obs_scale

    def to_dict(self) -> dict:
        return {"kind": self.kind, "scale": self.scale, "clip_range": self.clip_range,
                "obs_center": list(self.obs_center), "obs_scale": self.obs_scale}

    @classmethod
    def from_dict(cls, d: dict) -> "Representation":
        try:
            return cls(tuple(float(v) for v in d["obs_center"]), float(d["scale"]), float(d["clip_range"]),
                       float(d["obs_scale"]), d["kind"])
        except (KeyError, TypeError, ValueError) as e:
            raise MotioncompError(f"invalid representation config {d}: {e}") from None
