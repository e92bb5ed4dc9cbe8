"""Signed distances from spheres to obstacles (negative inside), batched and differentiable in torch.

Every function takes sphere centres ``p`` (..., 3) and radii ``r`` (broadcastable to p[..., 0]) and returns
the signed distance between the sphere's surface and the shape's, (...,).
"""

from __future__ import annotations

import torch


def sphere_sphere(p: torch.Tensor, r, center: torch.Tensor, radius: float) -> torch.Tensor:
    """‖p − centre‖ − r − radius."""
    return torch.linalg.vector_norm(p - center, dim=-1) - r - radius


def sphere_box(p: torch.Tensor, r, center: torch.Tensor, rotation: torch.Tensor, half: torch.Tensor) -> torch.Tensor:
    """Signed distance to the box of ``half`` extents about ``center`` turned by ``rotation`` (3, 3), minus r.

    Outside the box: the length of the excess over the half extents; inside: minus the depth to the nearest face.
    """
    local = (p - center) @ rotation  # rows: Rᵀ (p − c)
    d = local.abs() - half
    outside = torch.linalg.vector_norm(torch.clamp(d, min=0.0), dim=-1)
    inside = torch.clamp(d.max(dim=-1).values, max=0.0)
    return outside + inside - r


def sphere_capsule(p: torch.Tensor, r, start: torch.Tensor, end: torch.Tensor, radius: float) -> torch.Tensor:
    """Distance from p to the segment start-end, minus r and the capsule's radius."""
    ab = end - start
    s = torch.clamp(((p - start) @ ab) / (ab @ ab), 0.0, 1.0)
    closest = start + s[..., None] * ab
    return torch.linalg.vector_norm(p - closest, dim=-1) - r - radius


def sphere_plane(p: torch.Tensor, r, height: float) -> torch.Tensor:
    """Height of the sphere's lowest point above the horizontal plane z = ``height``."""
    return p[..., 2] - height - r
