"""Self-collision between non-adjacent links, from the arm's collision spheres (:mod:`motioncomp.scene.arm`).

Pairs of links that are never compared:

- adjacent links (parent and child share a joint; their spheres overlap at every pose), and
- :data:`EXCLUDED_PAIRS`: (fr3_link5, fr3_link7), whose spheres overlap in 81% of uniformly random joint
  vectors within the limits (the wrist's cover is coarse next to link 6, which is short), and
  (fr3_link2, fr3_link4), 8%, where MuJoCo's collision meshes never touched in the same 3000 random
  vectors. Every other non-adjacent pair is clear at home (the closest, fr3_link3 to fr3_link5, by 3.2 cm).
"""

from __future__ import annotations

import numpy as np
import torch

from motioncomp.constraints.costs import CM, hinge2, state_subset
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.arm import ArmSpheres, default_arm

EXCLUDED_PAIRS = frozenset({("fr3_link5", "fr3_link7"), ("fr3_link2", "fr3_link4")})


def link_index(body: str) -> int:
    """The chain position of an FR3 link body ``fr3_linkK`` (K)."""
    return int(body.removeprefix("fr3_link"))


def checked_pairs(arm: ArmSpheres, excluded=EXCLUDED_PAIRS) -> tuple[np.ndarray, np.ndarray]:
    """Sphere index pairs (i, j), i < j, of links that are neither one link, adjacent, nor an ``excluded`` pair."""
    names = arm.body_names
    ii, jj = [], []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            a, b = sorted((names[i], names[j]))
            if abs(link_index(a) - link_index(b)) >= 2 and (a, b) not in excluded:
                ii.append(i)
                jj.append(j)
    return np.array(ii), np.array(jj)


def self_distances(q: torch.Tensor, arm: ArmSpheres | None = None, pairs=None) -> torch.Tensor:
    """Signed distances (..., P) between the spheres of the checked link pairs at joint vectors q (..., 7)."""
    arm = default_arm() if arm is None else arm
    i, j = checked_pairs(arm) if pairs is None else pairs
    p = arm.centres(q)
    r = arm.radii(p)
    i, j = torch.as_tensor(i, device=p.device), torch.as_tensor(j, device=p.device)
    return torch.linalg.vector_norm(p[..., i, :] - p[..., j, :], dim=-1) - r[i] - r[j]


class SelfCollisionCost:
    """Σ over states and the checked sphere pairs of hinge²(margin − distance), in centimetres (like the others)."""

    name = "self_collision"

    def __init__(self, margin: float = 0.0, arm: ArmSpheres | None = None, states: int | None = 17):
        if not (np.isfinite(margin) and margin >= 0):
            raise MotioncompError(f"self-collision margin must be a finite non-negative distance (m), got {margin}")
        self.margin, self.arm, self.states = float(margin), default_arm() if arm is None else arm, states
        self.pairs = checked_pairs(self.arm)

    def __call__(self, q: torch.Tensor) -> torch.Tensor:
        """The cost (B,) of trajectories q (B, L+1, 7)."""
        idx = state_subset(q.shape[1], self.states)
        d = self_distances(q if idx is None else q[:, idx.to(q.device)], self.arm, self.pairs)
        return hinge2(CM * (self.margin - d)).flatten(1).sum(1)
