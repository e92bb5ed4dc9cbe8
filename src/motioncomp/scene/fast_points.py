"""Points fixed to the arm's bodies (the collision spheres' centres) as a torch function with an analytic
Jacobian: the forward pass runs the NumPy chain of :class:`motioncomp.robot.kinematics.ForwardKinematics`
(float64, each hinge a rotation of two columns), the backward pass uses ∂p/∂q_j = a_j × (p − o_j) for every
joint j above the point's body (a_j, o_j: the joint's world axis and anchor). Equal to differentiating
``TorchKinematics.points`` with autograd (test), and several times cheaper for the many small batches that
guidance evaluates (docs/constraints.md).
"""

from __future__ import annotations

import numpy as np
import torch

from motioncomp.robot.kinematics import ForwardKinematics, default_fk


class BodyPoints:
    """World positions of points (``body`` ids, ``local`` offsets in the body frames) for joint tensors."""

    def __init__(self, body: np.ndarray, local: np.ndarray, fk: ForwardKinematics | None = None):
        self.fk = default_fk() if fk is None else fk
        self.body = np.asarray(body)
        # offsets in the modified frames M = R @ B: p = x + R @ l = x + M @ (B.T @ l)
        self.local = np.stack([self.fk.basis[b].T @ l for b, l in zip(self.body, np.asarray(local, np.float64))])
        joints = [(i + 1, j) for i, (_, _, _, j) in enumerate(self.fk._bodies) if j is not None]
        self.joint_bodies = [b for b, _ in joints]
        self.adr = [j[0] for _, j in joints]
        self.anchor = [np.zeros(3) if j[2] is None else j[2] for _, j in joints]
        self.by_body = [(int(b), np.flatnonzero(self.body == b)) for b in np.unique(self.body)]
        parents = [0] + [p for p, _, _, _ in self.fk._bodies]
        # mask[j, p]: joint j moves point p (the joint's body is the point's body or one of its ancestors)
        self.mask = np.zeros((len(joints), len(self.body)), dtype=bool)
        for k, pb in enumerate(self.body):
            b = int(pb)
            while b > 0:
                if b in self.joint_bodies:
                    self.mask[self.joint_bodies.index(b), k] = True
                b = parents[b]

    def __call__(self, q: torch.Tensor) -> torch.Tensor:
        """Point positions (..., P, 3) for q (..., nq), differentiable in q (analytic backward)."""
        return _Points.apply(q, self)

    def forward_np(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points (n, P, 3) and the joints' world axes and anchors (n, J, 3) for q (n, nq)."""
        xs, Ms = self.fk.frames(q)
        pts = np.empty((q.shape[0], len(self.body), 3))
        for b, idx in self.by_body:
            pts[:, idx] = xs[b][:, None] + np.einsum("nij,pj->npi", Ms[b], self.local[idx])
        axes = np.stack([Ms[b][:, :, 2] for b in self.joint_bodies], 1)  # M e_z = R a
        anchors = np.stack([xs[b] + Ms[b] @ v for b, v in zip(self.joint_bodies, self.anchor)], 1)
        return pts, axes, anchors


class _Points(torch.autograd.Function):
    @staticmethod
    def forward(ctx, q: torch.Tensor, points: BodyPoints) -> torch.Tensor:
        lead = q.shape[:-1]
        flat = q.detach().reshape(-1, q.shape[-1]).to(torch.float64).cpu().numpy()
        pts, axes, anchors = points.forward_np(flat)
        ctx.points, ctx.lead, ctx.nq = points, lead, q.shape[-1]
        ctx.saved = (pts, axes, anchors, q.dtype, q.device)
        return torch.as_tensor(pts, dtype=q.dtype, device=q.device).reshape(*lead, *pts.shape[1:])

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        pts, axes, anchors, dtype, device = ctx.saved
        g = grad.detach().reshape(pts.shape).to(torch.float64).cpu().numpy()
        # dq_j = a_j · Σ_{p moved by j} (p − o_j) × g_p = a_j · (Σ p × g_p − o_j × Σ g_p)
        mask = ctx.points.mask.astype(np.float64)
        moment = np.einsum("jp,npk->njk", mask, np.cross(pts, g)) - np.cross(anchors, np.einsum("jp,npk->njk", mask, g))
        dq = np.zeros((pts.shape[0], ctx.nq))
        dq[:, ctx.points.adr] = np.einsum("njk,njk->nj", axes, moment)
        return torch.as_tensor(dq, dtype=dtype, device=device).reshape(*ctx.lead, ctx.nq), None
