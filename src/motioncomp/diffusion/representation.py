"""The coordinate system that every policy of a family shares: what the model sees and predicts.

Trajectories are modelled as joint displacements from the initial state, x_t = (q_t - q0) / scale
for t = 1..L, with ONE fixed constant ``scale`` (radians per unit) for all joints and all
policies. Displacements rather than absolute angles, because the motions are defined relative to
the start, so the model learns the primitive and not the start distribution; one constant rather
than per-dataset statistics, because composition adds the ε of several policies in one space,
which only means something when their x coordinates coincide.

``DEFAULT_SCALE`` = 0.25 rad was chosen from generated demonstrations (250 each, seed 0):
|q_t - q0| has an RMS of 0.24 rad (reach+x), 0.20 (reach+x|reach+y) and 0.09 (circle-yz), a
99th percentile of 0.87 / 0.79 / 0.30 rad and a maximum of 1.56 rad (joint 4 of a 25 cm reach).
So x has unit RMS on the largest motions and stays within ±6.3.

The sampler clips its x0 estimate to ±``clip_range`` (units of x). With T = 100 and
``squaredcos_cap_v2``, sqrt(ᾱ_T) ≈ 5e-4: a direct ε-model's x0 estimate at the first reverse
steps is its ε error times ~2000, and unclipped samples drift by radians. ``DEFAULT_CLIP`` = 8
(±2 rad) holds the largest displacement in the data (1.56 rad) with a 28% margin and still
bounds a runaway sample to ±2 rad about q0. It was chosen together with the policies' v
parameterisation (``motioncomp.diffusion.eps_model``), which makes the high-noise x0 estimates
bounded: there the clip rarely acts, and clip 4 and clip 8 gave identical MMD-FK and mode shares
(reach+x|reach+y, 400 samples). With a direct ε-model the clip did matter: on reach+x, DDPM
MMD-FK rose from -0.008 (clip 4) to +0.009 (clip 8) and the mean reach from 20.3 to 22.4 cm (the
demonstrations': 19.8), because the clipped noise of the first steps overdisperses the samples;
a tight clip would then truncate the 13% of reach+x demonstrations that move a joint > 1 rad.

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
