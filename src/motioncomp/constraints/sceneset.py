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

from motioncomp.constraints.costs import CM, hinge2, state_subset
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
    """Σ hinge²(margin − distance) over states, arm spheres and the row's own scene (the table included)."""

    name = "obstacles"

    def __init__(self, scenes: Sequence[Scene], starts: np.ndarray, margin: float = 0.02,
                 arm: ArmSpheres | None = None, states: int | None = 17):
        starts = np.asarray(starts, dtype=np.float64)
        if len(scenes) != len(starts):
            raise MotioncompError(f"got {len(scenes)} scenes for {len(starts)} start states")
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

    def rows(self, q: torch.Tensor) -> torch.Tensor:
        """The scene index (B,) of each trajectory of q (B, T, 7), from its first state."""
        d = torch.cdist(q[:, 0].detach().double(), self.starts.to(q.device))
        best, idx = d.min(1)
        if bool((best > 1e-4).any()):
            raise MotioncompError("a trajectory starts at none of the scene set's start states")
        return idx

    def distances(self, q: torch.Tensor) -> torch.Tensor:
        """Signed distances (B, T', S, K) from the arm spheres to each row's obstacles and table (T' states)."""
        idx = self.rows(q)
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
        return hinge2(CM * (self.margin - self.distances(q))).flatten(1).sum(1)
