"""Batched, differentiable forward kinematics in torch, read from the MuJoCo model's own kinematic tree.

For body b with parent p: x_b = x_p + R_p·pos_b, R_b = R_p·Q_b (body_pos, body_quat); a hinge with axis a
(body frame) and anchor c turns R_b by the angle q − qpos0 about a and keeps the anchor in place:
x_b ← x_b + R_b⁰·c − R_b·c. That is exactly what ``mujoco.mj_kinematics`` computes (the test compares in
float64 on random configurations). Only hinge joints (the FR3's) are supported.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

from motioncomp.robot.fr3 import load_fr3
from motioncomp.runtime.errors import MotioncompError


def _quat_mat(q: np.ndarray) -> np.ndarray:
    m = np.empty(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=np.float64))
    return m.reshape(3, 3)


class TorchKinematics:
    """Body frames (positions and rotations) of an ``MjModel`` of hinge joints for batches of joint vectors."""

    def __init__(self, model: mujoco.MjModel | None = None):
        model = load_fr3() if model is None else model
        self.nq, self.nbody = int(model.nq), int(model.nbody)
        self.body_names = tuple(model.body(b).name for b in range(model.nbody))
        self._parent = [int(p) for p in model.body_parentid]
        self._pos = [np.array(model.body_pos[b], dtype=np.float64) for b in range(model.nbody)]
        self._rot = [_quat_mat(model.body_quat[b]) for b in range(model.nbody)]
        self._joint: list[tuple[int, float, np.ndarray, np.ndarray] | None] = [None] * model.nbody
        for b in range(1, model.nbody):
            n = int(model.body_jntnum[b])
            if n == 0:
                continue
            j = int(model.body_jntadr[b])
            if n > 1 or model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                raise MotioncompError(f"body '{self.body_names[b]}': only one hinge joint per body is supported")
            adr = int(model.jnt_qposadr[j])
            axis = np.array(model.jnt_axis[j], dtype=np.float64)
            self._joint[b] = (adr, float(model.qpos0[adr]), axis / np.linalg.norm(axis),
                              np.array(model.jnt_pos[j], dtype=np.float64))
        self._cache: dict = {}

    def _consts(self, dtype: torch.dtype, device: torch.device) -> dict:
        key = (dtype, device)
        if key not in self._cache:
            t = lambda a: torch.as_tensor(a, dtype=dtype, device=device)  # noqa: E731
            joints = {}
            for b, j in enumerate(self._joint):
                if j is not None:
                    adr, q0, a, c = j
                    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
                    joints[b] = (adr, q0, t(K), t(K @ K), t(c))
            self._cache[key] = {"pos": [t(p) for p in self._pos], "rot": [t(r) for r in self._rot], "joints": joints}
        return self._cache[key]

    def frames(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """World positions (..., nbody, 3) and rotations (..., nbody, 3, 3) of every body (like xpos, xmat)."""
        if q.shape[-1] != self.nq:
            raise MotioncompError(f"joint tensor must have shape (..., {self.nq}), got {tuple(q.shape)}")
        c = self._consts(q.dtype, q.device)
        lead = q.shape[:-1]
        eye = torch.eye(3, dtype=q.dtype, device=q.device)
        xs = [torch.zeros(*lead, 3, dtype=q.dtype, device=q.device)]
        Rs = [eye.expand(*lead, 3, 3)]
        for b in range(1, self.nbody):
            Rp, xp = Rs[self._parent[b]], xs[self._parent[b]]
            x = xp + Rp @ c["pos"][b]
            R = Rp @ c["rot"][b]
            if b in c["joints"]:
                adr, q0, K, K2, anchor = c["joints"][b]
                th = (q[..., adr] - q0)[..., None, None]
                Rj = eye + torch.sin(th) * K + (1.0 - torch.cos(th)) * K2
                R_new = R @ Rj
                x = x + R @ anchor - R_new @ anchor
                R = R_new
            xs.append(x)
            Rs.append(R)
        return torch.stack(xs, -2), torch.stack(Rs, -3)

    def points(self, q: torch.Tensor, body: torch.Tensor, local: torch.Tensor) -> torch.Tensor:
        """World positions (..., P, 3) of points given in body frames: ``body`` (P,) ids, ``local`` (P, 3)."""
        x, R = self.frames(q)
        local = local.to(q.dtype)
        return x[..., body, :] + (R[..., body, :, :] @ local[..., None]).squeeze(-1)
