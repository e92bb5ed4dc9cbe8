"""Obstacle clearance when every trajectory of a batch has its own scene (one scene per start state).

The scenes' spheres and boxes are padded into tensors (a padding obstacle sits 1 km away), so one batched
evaluation serves every scene. A row's scene is found from its first state, which every representation
decodes to the row's q0 exactly, so the cost works under any repetition of the rows (smc's particles).
Capsules are not supported here (the scene generator makes none).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from motioncomp.constraints.costs import CM, ee_positions, hinge2, state_subset
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.arm import ArmSpheres, default_arm
from motioncomp.scene.shapes import Box, Scene, Sphere

FAR = 1000.0  # metres: where padding obstacles sit
NO_TABLE = -FAR


def _pad(rows: list[list[np.ndarray]], width: int, fill: np.ndarray) -> np.ndarray:
    k = max([len(r) for r in rows] + [1])
    return np.stack([np.stack(list(r) + [fill] * (k - len(r))) if r or k else fill[None] for r in rows]).reshape(
        len(rows), k, width)


class SceneSetCost:
    """Σ hinge²(margin − distance) over states, arm spheres and the row's own scene (the table included; the margin
    capped at each sphere's distance at the row's start, so one already closer at q0 is kept from coming closer); with
    ``goals`` (N, 3), plus the row's goal term hinge²(‖ee(final state) − goal‖ − goal_tolerance) (cm, as
    :class:`~motioncomp.constraints.costs.PointCost`)."""

    name = "obstacles"

    def __init__(self, scenes: Sequence[Scene], starts: np.ndarray, margin: float = 0.02,
                 arm: ArmSpheres | None = None, states: int | None = 17, goals: np.ndarray | None = None,
                 goal_tolerance: float = 0.01):
        starts = np.asarray(starts, dtype=np.float64)
        if len(scenes) != len(starts):
            raise MotioncompError(f"got {len(scenes)} scenes for {len(starts)} start states")
        if goals is not None and np.shape(goals) != (len(starts), 3):
            raise MotioncompError(f"goals must be one end-effector point (3,) per start, got shape {np.shape(goals)}")
        self.goals = None if goals is None else torch.as_tensor(np.asarray(goals, dtype=np.float64))
        self.goal_tolerance = float(goal_tolerance)
        self.arm, self.margin, self.states = default_arm() if arm is None else arm, float(margin), states
        self.starts = torch.as_tensor(starts)
        sph, box = [], []
        for s in scenes:
            if any(not isinstance(o, (Sphere, Box)) for o in s.obstacles):
                raise MotioncompError("a scene set's obstacles must be spheres or boxes")
            sph.append([np.array([*o.center, o.radius]) for o in s.obstacles if isinstance(o, Sphere)])
            box.append([np.concatenate([o.center, o.half_extents, o.rotation().ravel()])
                        for o in s.obstacles if isinstance(o, Box)])
        self.spheres = torch.as_tensor(_pad(sph, 4, np.array([FAR, FAR, FAR, 0.01])))
        self.boxes = torch.as_tensor(_pad(box, 15, np.concatenate([[FAR] * 3, [0.01] * 3, np.eye(3).ravel()])))
        self.tables = torch.tensor([NO_TABLE if s.table is None else s.table for s in scenes], dtype=torch.float64)
        # A sphere closer than the margin at q0 (the scenes keep the meshes, not the larger spheres, clear there)
        # is asked to stay no closer than it starts: a clearance that no trajectory from q0 can reach is not asked.
        start = self.distances(self.starts[:, None]).squeeze(1) if len(starts) else torch.zeros(0, 1, 1)
        self.demand = torch.clamp(start, max=self.margin)  # (N, S, K)

    def rows(self, q: torch.Tensor) -> torch.Tensor:
        """The scene index (B,) of each trajectory of q (B, T, 7), from its first state."""
        d = torch.cdist(q[:, 0].detach().double(), self.starts.to(q.device))
        best, idx = d.min(1)
        if bool((best > 1e-4).any()):
            raise MotioncompError("a trajectory starts at none of the scene set's start states")
        return idx

    def distances(self, q: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        """Signed distances (B, T', S, K) from the arm spheres to each row's obstacles and table (T' states);
        ``idx``: the rows' scene indices, where the caller already has them (:meth:`rows`)."""
        idx = self.rows(q) if idx is None else idx
        sub = state_subset(q.shape[1], self.states)
        p = self.arm.centres(q if sub is None else q[:, sub.to(q.device)])  # (B, T, S, 3)
        r = self.arm.radii(p)
        sp, bx = self.spheres.to(p)[idx], self.boxes.to(p)[idx]
        d_s = torch.linalg.vector_norm(p[:, :, :, None] - sp[:, None, None, :, :3], dim=-1) - r[:, None] \
            - sp[:, None, None, :, 3]
        rel = p[:, :, :, None] - bx[:, None, None, :, :3]
        rot = bx[:, :, 6:].reshape(*bx.shape[:2], 3, 3)
        local = torch.einsum("btskj,bkji->btski", rel, rot)  # Rᵀ (p − c)
        e = local.abs() - bx[:, None, None, :, 3:6]
        d_b = torch.linalg.vector_norm(torch.clamp(e, min=0.0), dim=-1) + torch.clamp(e.max(-1).values, max=0.0) \
            - r[:, None]
        d_t = p[..., 2] - self.tables.to(p)[idx][:, None, None] - r
        d_t = torch.where(self.arm.table_mask.to(p.device), d_t, torch.full_like(d_t, float("inf")))
        return torch.cat([d_s, d_b, d_t[..., None]], -1)

    def __call__(self, q: torch.Tensor) -> torch.Tensor:
        """The cost (B,) of trajectories q (B, T, 7)."""
        idx = self.rows(q)
        cost = hinge2(CM * (self.demand.to(q)[idx][:, None] - self.distances(q, idx))).flatten(1).sum(1)
        if self.goals is None:
            return cost
        err = torch.linalg.vector_norm(ee_positions(q[:, -1]) - self.goals.to(q)[idx], dim=-1)
        return cost + hinge2(CM * (err - self.goal_tolerance))
