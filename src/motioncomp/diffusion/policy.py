"""A trained diffusion policy: ε-network + schedule + representation, following the Denoiser protocol.

It offers group evaluation (``batch_key`` and ``eps_group``, see :mod:`motioncomp.diffusion.batch`),
which compositions use to evaluate several policies of one architecture together.
"""

from __future__ import annotations

from typing import Sequence

import torch

from motioncomp.diffusion.batch import PolicyGroup, architecture_key
from motioncomp.diffusion.representation import Representation
from motioncomp.diffusion.schedule import Schedule
from motioncomp.runtime.errors import MotioncompError

# The sampler clamps float32 x0 estimates to bounds computed from float32 q0, and the trajectory is decoded in
# float64 from the float64 q0: rounding (~1e-7 rad) could put a state just past a limit, so the box shrinks by this.
BOX_MARGIN = 1e-5  # rad


class Policy:
    """ε(x, t | q0) of one trained checkpoint.

    ``obs`` passed to :meth:`eps` is the raw initial state q0 in radians, (B, dof) or (1, dof);
    :meth:`cond` maps it to the model's conditioning with the representation's fixed normalisation
    (centred on the robot's home pose), which is the same for every policy of a family.
    """

    def __init__(self, model: torch.nn.Module, schedule: Schedule, representation: Representation,
                 config: dict, device: torch.device | str = "cpu"):
        self.model = model.eval().requires_grad_(False)
        self.schedule = schedule
        self.representation = representation
        self.config = config
        self.device = torch.device(device)
        mc = model.config
        self.event_shape: tuple[int, int] = (mc.horizon, mc.dof)
        self.clip_range: float = representation.clip_range
        self.signature: dict = {
            "horizon": config.get("horizon", mc.horizon),  # the trajectories' L (the model's rows may differ)
            "dof": mc.dof,
            "robot": config.get("robot"),
            "schedule": schedule.config.to_dict(),
            "representation": representation.to_dict(),
        }

    def x0_bounds(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The FR3's joint box, shrunk by ``BOX_MARGIN``, in model units for initial states ``obs`` (B, dof):
        each bound (B, 1, dof). x0 inside them decodes to states strictly inside the joint limits."""
        from motioncomp.robot.fr3 import joint_limits

        lower, upper = joint_limits()
        obs = torch.as_tensor(obs, dtype=torch.float32, device=self.device)
        return self.representation.bounds(obs, lower + BOX_MARGIN, upper - BOX_MARGIN)

    def cond(self, obs: torch.Tensor) -> torch.Tensor:
        """The model's conditioning for raw q0: (q0 - q_home) / obs_scale, (B, dof) float32 on the policy's device."""
        obs = torch.as_tensor(obs, device=self.device)
        if obs.ndim != 2 or obs.shape[1] != self.representation.dof:
            raise MotioncompError(f"obs must be q0 of shape (B, {self.representation.dof}), got {tuple(obs.shape)}")
        return self.representation.normalise_obs(obs.to(torch.float64)).to(torch.float32)

    @torch.no_grad()
    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """Predicted noise for x (B, L, dof) at steps t (B,) (or a scalar) given q0 ``obs``."""
        if obs is None:
            raise MotioncompError("a policy needs obs = q0 (B, dof)")
        x = x.to(device=self.device, dtype=torch.float32)
        B = x.shape[0]
        t = torch.as_tensor(t, device=self.device).long().reshape(-1)
        if t.numel() == 1:
            t = t.expand(B)
        c = self.cond(obs)
        if c.shape[0] == 1 and B > 1:
            c = c.expand(B, -1)
        return self.model(x, t, c)

    def energy(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """E(x, t | q0) per sample (B,) of an energy-parameterised policy (score = -∇_x E); differentiable in x."""
        energy = getattr(self.model, "energy", None)
        if energy is None:
            raise MotioncompError("this policy's model has no energy (train with --parameterisation energy)")
        c = self.cond(obs)
        t = torch.as_tensor(t, device=self.device).long().reshape(-1).expand(x.shape[0])
        return energy(x.to(device=self.device, dtype=torch.float32), t, c.expand(x.shape[0], -1) if c.shape[0] == 1 else c)

    @property
    def parameterisation(self) -> str | None:
        """How the model's output becomes ε (``v``, ``direct``, ``energy``), or None when it does not say."""
        return getattr(self.model, "parameterisation", None)

    def batch_key(self) -> tuple:
        """Policies with equal keys (same network architecture) can be evaluated as one :class:`PolicyGroup`."""
        return architecture_key(self.model)

    @classmethod
    def eps_group(cls, experts: Sequence["Policy"], weights: Sequence[float], batching: str = "auto") -> PolicyGroup:
        """The evaluator of Σ_i w_i ε_i for policies of one :meth:`batch_key` (``batching``: auto, vmap, models)."""
        return PolicyGroup(experts, weights, batching)

    def to(self, device: torch.device | str) -> "Policy":
        """Move the model to ``device`` (in place) and return self."""
        self.device = torch.device(device)
        self.model.to(self.device)
        return self

    def __repr__(self) -> str:
        return f"Policy(preset={self.config.get('preset')!r}, horizon={self.event_shape[0]}, step={self.config.get('step')})"
