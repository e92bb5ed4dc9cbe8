"""Batched forward kinematics of the FR3 in NumPy, matching MuJoCo's ``mj_kinematics``.

The kinematic tree is read once from the ``MjModel`` (body offsets, hinge anchors and axes) and
then evaluated for any batch of joint vectors ``(..., 7)``, a whole set of trajectories at once.

Every hinge is re-expressed as a rotation about z (each body frame ``R`` is carried as
``M = R @ B`` with ``B @ e_z = axis``), so applying a joint is a 2-D rotation of two columns
of ``M``; the fixed offsets between joints fold into one 3x3 product per body. On one core this
evaluates ~10^6 configurations/s (see ``motioncomp.bench.metrics.bench_fk``).

Control points (``ForwardKinematics.control_point_names``): one per body origin, keeping only
origins that move and that differ from every earlier kept origin, plus the end-effector site
last. For the FR3 that is ``fr3_link3, fr3_link4, fr3_link5, fr3_link7, attachment_site``:
``fr3_link0`` and ``fr3_link1`` never move (joint 1 turns about an axis through them),
``fr3_link2`` shares link 1's origin, and ``fr3_link6`` shares link 5's. Points that never move
add the same constant to every kernel value, and duplicates count one point twice, so both
would only dilute MMD-FK.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from motioncomp.robot.fr3 import EE_SITE, load_fr3
from motioncomp.runtime.errors import MotioncompError

_CHUNK = 4096  # configurations per pass; keeps the per-body working set in cache
_COINCIDE_TOL = 1e-9  # metres


def _quat_to_mat(quat: np.ndarray) -> np.ndarray:
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=np.float64))
    return mat.reshape(3, 3)


def _z_to_axis(axis: np.ndarray) -> np.ndarray:
    """A rotation ``B`` with ``B @ e_z = axis`` (identity when the axis already is z)."""
    z = axis / np.linalg.norm(axis)
    if np.allclose(z, [0.0, 0.0, 1.0]):
        return np.eye(3)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


def _as_numpy(q) -> np.ndarray:
    if hasattr(q, "detach"):  # a torch tensor; avoids importing torch here
        q = q.detach().cpu().numpy()
    return np.asarray(q, dtype=np.float64)


class ForwardKinematics:
    """Positions of the FR3's control points and end-effector pose for batches of joint vectors.

    All methods take ``q`` of shape ``(..., nq)`` (NumPy array, or a torch tensor, which is
    converted) and return float64 NumPy arrays with the same leading shape.
    """

    def __init__(self, model: mujoco.MjModel | None = None, ee_site: str = EE_SITE):
        model = load_fr3() if model is None else model
        self.nq = int(model.nq)
        bodies = []  # (parent, F, u, joint) with joint = (qposadr, qpos0, v) or None
        basis = [np.eye(3)]  # B per body; the world frame is the identity
        for b in range(1, model.nbody):
            parent = int(model.body_parentid[b])
            Bp, Q = basis[parent], _quat_to_mat(model.body_quat[b])
            njnt = int(model.body_jntnum[b])
            if njnt > 1:
                raise MotioncompError(f"body '{model.body(b).name}' has {njnt} joints; only one hinge per body is supported")
            joint = None
            B = np.eye(3)
            u = Bp.T @ model.body_pos[b]
            if njnt == 1:
                j = int(model.body_jntadr[b])
                if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                    raise MotioncompError(f"joint '{model.joint(j).name}' is not a hinge; only hinge joints are supported")
                B = _z_to_axis(model.jnt_axis[j])
                anchor = model.jnt_pos[j]
                u = Bp.T @ (model.body_pos[b] + Q @ anchor)
                adr = int(model.jnt_qposadr[j])
                joint = (adr, float(model.qpos0[adr]), B.T @ anchor if np.any(anchor) else None)
            bodies.append((parent, Bp.T @ Q @ B, u, joint))
            basis.append(B)
        self._bodies = bodies
        self.basis = tuple(basis)  # B per body: its frame R = M @ B.T (see the module docstring)
        self.body_names = tuple(model.body(b).name for b in range(model.nbody))

        try:
            site = model.site(ee_site)
        except KeyError:
            raise MotioncompError(f"the model has no site '{ee_site}'") from None
        sb = int(site.bodyid[0])
        self._site_body = sb
        self._site_pos = basis[sb].T @ model.site_pos[site.id]
        self._site_rot = basis[sb].T @ _quat_to_mat(model.site_quat[site.id])
        self.ee_site = ee_site

        self._points = self._select_control_points(model)
        self.control_point_names = tuple(self.body_names[b] for b in self._points) + (ee_site,)

    def _select_control_points(self, model: mujoco.MjModel) -> list[int]:
        """Bodies whose origins move and don't coincide with an earlier kept one, on fixed random samples."""
        lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
        rng = np.random.default_rng(0)
        q = np.tile(model.qpos0, (64, 1))
        for j in range(model.njnt):
            a = int(model.jnt_qposadr[j])
            q[:, a] = rng.uniform(lo[j], hi[j], 64) if model.jnt_limited[j] else rng.uniform(-np.pi, np.pi, 64)
        xpos, _ = self._forward(q)
        kept: list[int] = []
        for b in range(1, model.nbody):
            moves = np.ptp(xpos[b], axis=0).max() > _COINCIDE_TOL
            duplicate = any(np.abs(xpos[b] - xpos[k]).max() <= _COINCIDE_TOL for k in kept)
            if moves and not duplicate:
                kept.append(b)
        return kept

    def _forward(self, q: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Origins ``x`` (n, 3) and modified frames ``M`` (n, 3, 3) of all bodies, q of shape (n, nq)."""
        n = q.shape[0]
        xs = [np.zeros((n, 3))]
        Ms = [np.broadcast_to(np.eye(3), (n, 3, 3))]
        for parent, F, u, joint in self._bodies:
            Mp, xp = Ms[parent], xs[parent]
            x = xp + Mp @ u
            M = Mp @ F
            if joint is not None:
                adr, q0, v = joint
                theta = q[:, adr] - q0
                c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
                c0, c1 = M[:, :, 0].copy(), M[:, :, 1]
                M[:, :, 0] = c * c0 + s * c1
                M[:, :, 1] = c * c1 - s * c0
                if v is not None:  # anchor off the body origin: the origin swings about it
                    x = x - M @ v
            xs.append(x)
            Ms.append(M)
        return xs, Ms

    def frames(self, q: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Origins (n, 3) and modified frames M = R @ B (n, 3, 3) of every body (``basis``) for q (n, nq)."""
        return self._forward(np.asarray(q, dtype=np.float64))

    def _batched(self, q, fn, widths: tuple[tuple[int, ...], ...]) -> tuple[np.ndarray, ...]:
        q = _as_numpy(q)
        if q.ndim == 0 or q.shape[-1] != self.nq:
            raise MotioncompError(f"joint array must have shape (..., {self.nq}), got {q.shape}")
        lead = q.shape[:-1]
        flat = q.reshape(-1, self.nq)
        outs = tuple(np.empty((flat.shape[0],) + w) for w in widths)
        for start in range(0, flat.shape[0], _CHUNK):
            sl = slice(start, start + _CHUNK)
            for out, part in zip(outs, fn(flat[sl])):
                out[sl] = part
        return tuple(o.reshape(lead + o.shape[1:]) for o in outs)

    def _site(self, xs, Ms) -> tuple[np.ndarray, np.ndarray]:
        Mb = Ms[self._site_body]
        return xs[self._site_body] + Mb @ self._site_pos, Mb @ self._site_rot

    def points(self, q) -> np.ndarray:
        """Control-point positions ``(..., M, 3)`` in ``control_point_names`` order (ee last)."""

        def fn(qc):
            xs, Ms = self._forward(qc)
            ee, _ = self._site(xs, Ms)
            return (np.stack([xs[b] for b in self._points] + [ee], axis=1),)

        return self._batched(q, fn, ((len(self.control_point_names), 3),))[0]

    def ee(self, q) -> np.ndarray:
        """End-effector site positions ``(..., 3)``."""
        return self.ee_pose(q)[0]

    def ee_pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """End-effector site positions ``(..., 3)`` and rotation matrices ``(..., 3, 3)`` (world from site)."""
        return self._batched(q, lambda qc: self._site(*self._forward(qc)), ((3,), (3, 3)))

    def body_positions(self, q) -> np.ndarray:
        """Origins of all bodies ``(..., nbody, 3)`` in model order (``body_names``), like ``data.xpos``."""
        fn = lambda qc: (np.stack(self._forward(qc)[0], axis=1),)  # noqa: E731
        return self._batched(q, fn, ((len(self.body_names), 3),))[0]


@functools.lru_cache(maxsize=None)
def default_fk() -> ForwardKinematics:
    """The shared :class:`ForwardKinematics` of the FR3 (built once)."""
    return ForwardKinematics()
