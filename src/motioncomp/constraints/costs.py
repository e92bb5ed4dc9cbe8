"""Costs on whole joint trajectories q (B, L+1, 7), float64, differentiable, per trajectory (B,).

Distances are in centimetres inside the costs (a residual of 1 means 1 cm), so a cost of order one is a
violation of order a centimetre and the costs' weights are comparable. Each cost is a sum of squared hinges:
zero where the constraint holds, growing quadratically with the violation.
"""

from __future__ import annotations

import functools

import numpy as np
import torch

from motioncomp.robot.fr3 import EE_SITE, joint_limits, load_fr3
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.arm import ArmSpheres, clearances, default_arm
from motioncomp.scene.shapes import Scene

CM = 100.0  # residuals in centimetres


def hinge2(residual: torch.Tensor) -> torch.Tensor:
    """max(residual, 0)², elementwise."""
    return torch.clamp(residual, min=0.0).square()


def state_subset(n: int, states: int | None) -> torch.Tensor | None:
    """Indices of ``states`` evenly spaced states of n (first and last included), or None for all of them."""
    if states is None or states >= n:
        return None
    return torch.unique(torch.linspace(0, n - 1, states).round().long())


class ClearanceCost:
    """Σ over states, arm spheres and the scene's obstacles (the table included) of hinge²(margin − distance).

    ``states``: evaluated on that many evenly spaced states of the trajectory (None: all), since a smooth
    trajectory's clearance changes little between neighbours and the cost's price grows with the states.
    """

    name = "obstacles"

    def __init__(self, scene: Scene, margin: float = 0.02, arm: ArmSpheres | None = None, states: int | None = 17):
        if scene.empty:
            raise MotioncompError("an obstacle constraint needs a scene with obstacles or a table")
        if not (np.isfinite(margin) and margin >= 0):
            raise MotioncompError(f"clearance margin must be a finite non-negative distance (m), got {margin}")
        if states is not None and not (isinstance(states, int) and states >= 2):
            raise MotioncompError(f"clearance states must be an integer >= 2 or None, got {states!r}")
        self.scene, self.margin, self.arm = scene, float(margin), default_arm() if arm is None else arm
        self.states = states

    def __call__(self, q: torch.Tensor) -> torch.Tensor:
        """The cost (B,) of trajectories q (B, L+1, 7)."""
        idx = state_subset(q.shape[1], self.states)
        d = clearances(self.scene, q if idx is None else q[:, idx.to(q.device)], self.arm)
        return hinge2(CM * (self.margin - d)).flatten(1).sum(1)


@functools.lru_cache(maxsize=None)
def _ee_point() -> tuple[int, tuple[float, ...]]:
    m = load_fr3()
    site = m.site(EE_SITE)
    return int(site.bodyid[0]), tuple(float(v) for v in m.site_pos[site.id])


def ee_positions(q: torch.Tensor, arm: ArmSpheres | None = None) -> torch.Tensor:
    """End-effector site positions (..., 3) of joint vectors (..., 7), differentiable."""
    arm = default_arm() if arm is None else arm
    body, pos = _ee_point()
    p = arm.kinematics.points(q, torch.tensor([body], device=q.device), torch.tensor([pos], device=q.device))
    return p[..., 0, :]


class PointCost:
    """hinge²(‖ee(q at time fraction ``fraction``) − point‖ − tolerance): a goal (fraction 1) or a via point."""

    def __init__(self, point, fraction: float = 1.0, tolerance: float = 0.01, name: str = "goal"):
        self.point = np.asarray(point, dtype=np.float64)
        if self.point.shape != (3,) or not np.all(np.isfinite(self.point)):
            raise MotioncompError(f"{name} must be 3 finite numbers (m), got {point}")
        if not 0.0 < fraction <= 1.0:
            raise MotioncompError(f"{name} time fraction must be in (0, 1], got {fraction}")
        if not (np.isfinite(tolerance) and tolerance >= 0):
            raise MotioncompError(f"{name} tolerance must be a finite non-negative distance (m), got {tolerance}")
        self.fraction, self.tolerance, self.name = float(fraction), float(tolerance), name

    def __call__(self, q: torch.Tensor) -> torch.Tensor:
        """The cost (B,) of trajectories q (B, L+1, 7)."""
        k = int(round(self.fraction * (q.shape[1] - 1)))
        ee = ee_positions(q[:, k])
        err = torch.linalg.vector_norm(ee - torch.as_tensor(self.point, dtype=q.dtype, device=q.device), dim=-1)
        return hinge2(CM * (err - self.tolerance))


class JointLimitCost:
    """Σ over states and joints of hinge²(margin − distance to the nearer joint limit), in centi-radians."""

    name = "joint_limits"

    def __init__(self, margin: float = 0.05):
        if not (np.isfinite(margin) and margin >= 0):
            raise MotioncompError(f"joint-limit margin must be a finite non-negative angle (rad), got {margin}")
        self.margin = float(margin)
        self.lower, self.upper = joint_limits()

    def __call__(self, q: torch.Tensor) -> torch.Tensor:
        """The cost (B,) of trajectories q (B, L+1, 7)."""
        lo = torch.as_tensor(self.lower, dtype=q.dtype, device=q.device)
        hi = torch.as_tensor(self.upper, dtype=q.dtype, device=q.device)
        gap = torch.minimum(q - lo, hi - q)
        return hinge2(CM * (self.margin - gap)).flatten(1).sum(1)
