"""The arm as spheres per link (fitted by :mod:`motioncomp.scene.fit_spheres`), placed by torch kinematics,
and the signed clearance between them and a scene's obstacles."""

from __future__ import annotations

import functools
import json

import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene import distance
from motioncomp.scene.fast_points import BodyPoints
from motioncomp.scene.fit_spheres import DATA
from motioncomp.scene.mjmodel import BASE_LINKS
from motioncomp.scene.shapes import Box, Capsule, Scene, Sphere
from motioncomp.scene.torch_fk import TorchKinematics


class ArmSpheres:
    """World centres and radii of the arm's collision spheres for batches of joint vectors."""

    def __init__(self, kinematics: TorchKinematics | None = None, data: dict | None = None):
        self.kinematics = TorchKinematics() if kinematics is None else kinematics
        if data is None:
            try:
                data = json.loads(DATA.read_text())
            except (OSError, ValueError) as e:
                raise MotioncompError(f"cannot read the arm's sphere model {DATA}: {e} "
                                      "(refit: python -m motioncomp.scene.fit_spheres)") from None
        names = self.kinematics.body_names
        spheres = data["spheres"]
        self.body_names = tuple(s["body"] for s in spheres)
        self._body = torch.tensor([names.index(b) for b in self.body_names])
        self._local = torch.tensor([s["center"] for s in spheres], dtype=torch.float64)
        self._radius = torch.tensor([s["radius"] for s in spheres], dtype=torch.float64)
        # Spheres of links that can approach the table (the base links stand on it).
        self.table_mask = torch.tensor([b not in BASE_LINKS for b in self.body_names])
        self._fast = BodyPoints(self._body.numpy(), self._local.numpy())

    def __len__(self) -> int:
        return len(self.body_names)

    def radii(self, like: torch.Tensor) -> torch.Tensor:
        """Radii (S,) in the dtype and on the device of ``like``."""
        return self._radius.to(dtype=like.dtype, device=like.device)

    def centres(self, q: torch.Tensor, autograd: bool = False) -> torch.Tensor:
        """Sphere centres (..., S, 3) for joint vectors q (..., 7); differentiable in q, by the analytic Jacobian
        (:mod:`motioncomp.scene.fast_points`) or, with ``autograd``, through the torch chain."""
        if autograd:
            return self.kinematics.points(q, self._body.to(q.device), self._local.to(q.device))
        return self._fast(q)


@functools.lru_cache(maxsize=None)
def default_arm() -> ArmSpheres:
    """The shared :class:`ArmSpheres` of the FR3 (built once)."""
    return ArmSpheres()


def obstacle_distance(o, p: torch.Tensor, r) -> torch.Tensor:
    """Signed distance (...,) from spheres at ``p`` (..., 3) of radii ``r`` to the obstacle ``o`` (negative inside)."""
    t = lambda v: torch.as_tensor(v, dtype=p.dtype, device=p.device)  # noqa: E731
    if isinstance(o, Sphere):
        return distance.sphere_sphere(p, r, t(o.center), o.radius)
    if isinstance(o, Box):
        return distance.sphere_box(p, r, t(o.center), t(o.rotation()), t(o.half_extents))
    if isinstance(o, Capsule):
        return distance.sphere_capsule(p, r, t(o.start), t(o.end), o.radius)
    raise MotioncompError(f"no distance for obstacle {type(o).__name__}")


def clearances(scene: Scene, q: torch.Tensor, arm: ArmSpheres | None = None) -> torch.Tensor:
    """Signed distances (..., S, K) from each arm sphere to each of the scene's K obstacles (the table last).

    Table distances of the base links' spheres are +inf (they stand on it). K = 0 for an empty scene.
    """
    arm = default_arm() if arm is None else arm
    p = arm.centres(q)
    r = arm.radii(p)
    cols = [obstacle_distance(o, p, r) for o in scene.obstacles]
    if scene.table is not None:
        d = distance.sphere_plane(p, r, scene.table)
        cols.append(torch.where(arm.table_mask.to(p.device), d, torch.full_like(d, float("inf"))))
    if not cols:
        return p.new_zeros(*p.shape[:-1], 0)
    return torch.stack(cols, -1)


def min_clearance(scene: Scene, q: torch.Tensor, arm: ArmSpheres | None = None) -> torch.Tensor:
    """The smallest signed clearance over spheres and obstacles per joint vector (...,); +inf for an empty scene."""
    c = clearances(scene, q, arm)
    if c.shape[-1] == 0:
        return torch.full(q.shape[:-1], float("inf"), dtype=q.dtype, device=q.device)
    return c.flatten(-2).min(-1).values
