"""The FR3 end-effector Jacobian and bounds on its derivatives, per configuration.

For a chain of revolute joints the geometric Jacobian's column i is ``[z_i x (p - o_i); z_i]``
(joint axis z_i through o_i, end-effector site p). Differentiating it by joint l rotates a
vector by a unit axis, so (Jacobi identity) its linear part has norm at most the distance of p
from the axis of joint max(i, l), and its angular part at most 1 (0 when l >= i). Hence
``|dJ[u] w| <= H |u| |w|`` with ``H`` the spectral norm of the 7x7 matrix of those per-column
bounds; it depends only on the robot's geometry at q.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from motioncomp.robot.fr3 import DOF, EE_SITE, load_fr3


@dataclass(frozen=True)
class JacobianTerms:
    """Per-configuration Jacobian quantities for a path of n configurations."""

    sigma: np.ndarray  # (n,) smallest singular value of the site Jacobian
    curvature: np.ndarray  # (n,) H: bound on the first derivative of the Jacobian


class SiteJacobian:
    """Evaluates :class:`JacobianTerms` of the FR3 end-effector site with MuJoCo (one private MjData)."""

    def __init__(self, model: mujoco.MjModel | None = None):
        self.model = load_fr3() if model is None else model
        self.data = mujoco.MjData(self.model)
        self._site = self.model.site(EE_SITE).id
        self._joints = np.arange(DOF)
        idx = np.arange(DOF)
        self._after2 = np.maximum.outer(idx, idx)  # joint whose axis matters for d j_i / d q_l
        self._before = (idx[None, :] < idx[:, None]).astype(float)  # l < i: the axis z_i turns

    def _jacobian(self, q: np.ndarray) -> np.ndarray:
        m, d = self.model, self.data
        d.qpos[:DOF] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        jac = np.zeros((6, m.nv))
        mujoco.mj_jacSite(m, d, jac[:3], jac[3:], self._site)
        return jac[:, :DOF]

    def _kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Site Jacobian (6, 7) and the distances of the site from the joint axes (7,)."""
        jac, d = self._jacobian(q), self.data
        rel = d.site_xpos[self._site] - d.xanchor[self._joints]
        axis = d.xaxis[self._joints]
        r = np.linalg.norm(rel - np.sum(rel * axis, axis=1, keepdims=True) * axis, axis=1)
        return jac, r

    def min_norm_step(self, q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        """The minimum-norm joint step (7,) with ``J(q) dq = twist`` (6,): ``J^T (J J^T)^-1 twist``."""
        jac = self._jacobian(np.asarray(q, dtype=np.float64))
        return jac.T @ np.linalg.solve(jac @ jac.T, twist)

    def terms(self, q: np.ndarray) -> JacobianTerms:
        """The Jacobian terms at every configuration of a path ``q`` (n, 7)."""
        q = np.atleast_2d(np.asarray(q, dtype=np.float64))
        jac, r = (np.stack(a) for a in zip(*(self._kinematics(x) for x in q)))
        s = np.linalg.svd(jac, compute_uv=False)
        c1 = np.sqrt(r[:, self._after2] ** 2 + self._before)
        return JacobianTerms(s[:, -1], np.linalg.norm(c1, 2, axis=(1, 2)))
