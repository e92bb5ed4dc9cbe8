"""Damped-least-squares differential IK for the FR3 end-effector site, built on mink.

Each control step solves one small QP (mink, solver ``daqp``): a ``FrameTask`` on
``attachment_site`` (position and orientation), a low-cost ``PostureTask`` that settles the
redundant degree of freedom, Levenberg-Marquardt damping, joint-position limits shrunk by a
margin, and a per-step joint-velocity bound. mink's ``solve_ik`` costs ~0.1 ms per call here,
so no hand-written DLS is needed (250 demonstrations of 64 steps take well under the 10 s
target; see ``motioncomp.bench.data``).

Every control step takes the same number, ``substeps``, of QP solves (sub-iterations) towards
its target; the velocity bound applies to their sum, so the step still respects it. The count is
fixed: had it depended on the residual (stop once within a tolerance), the first step that needs
one more solve would remove the residual the fewer solves leave all at once, a single-step kink in
the joints (docs/demo-quality.md).

Near a singularity of the 6-D end-effector task, tracking adds singularity-robust damping
(Nakamura and Hanafusa 1986; Chiaverini 1997): with sigma the smallest singular value of the
site Jacobian, the damping is ``singular_damping * (1 - (sigma / singular_threshold)^2)`` when
sigma is below the threshold and zero otherwise. Without it the QP's step along the weak direction
grows like 1/sigma, overshoots, is clipped by the velocity bound and overshoots back: the joints
chatter between two configurations (see docs/demo-quality.md). Paths that stay clear of the
threshold are solved exactly as without it. ``TrackResult.min_sigma`` says how close a path came, so a
caller can tell a path that entered the band (``motioncomp.data.generate`` redraws those).
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from motioncomp.robot.fr3 import DOF, EE_SITE, home_qpos, joint_limits, load_fr3

# Franka Research 3 joint velocity limits (rad/s), from the FR3 datasheet; the MJCF has none.
FR3_MAX_JOINT_VELOCITY = np.array([2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26])


@dataclass(frozen=True)
class IKConfig:
    """Settings of the differential IK (units: metres, radians, seconds)."""

    dt: float = 1.0 / 20.0  # control period
    position_cost: float = 1.0  # per metre
    orientation_cost: float = 1.0  # per radian
    posture_cost: float = 1e-3  # small: acts (mostly) in the null space of the frame task
    lm_damping: float = 1e-3  # FrameTask Levenberg-Marquardt term, grows with the error
    damping: float = 1e-6  # global damping on the diagonal (the "DLS" part)
    limit_margin: float = 0.05  # rad kept clear of every joint limit
    velocity_fraction: float = 0.75  # of FR3_MAX_JOINT_VELOCITY per step (0.5 starved -x moves near the base)
    substeps: int = 2  # QP solves per control step, the same on every step
    solver: str = "daqp"
    singular_threshold: float = 0.03  # smallest singular value of the site Jacobian below which damping starts
    singular_damping: float = 9e-4  # damping at an exact singularity (threshold squared; tracking only)


class _StepLimit(mink.Limit):
    """|dq_acc + dq| <= bound per joint, where dq_acc is what earlier sub-iterations moved."""

    def __init__(self, dof: int):
        self.bound = np.full(dof, np.inf)
        self.accumulated = np.zeros(dof)
        self._G = np.vstack([np.eye(dof), -np.eye(dof)])

    def compute_qp_inequalities(self, configuration: mink.Configuration, dt: float) -> mink.Constraint:
        """|accumulated + Δq| <= bound on every joint, as mink's G·Δq <= h."""
        h = np.concatenate([self.bound - self.accumulated, self.bound + self.accumulated])
        return mink.Constraint(G=self._G, h=np.maximum(h, 0.0))


@dataclass
class TrackResult:
    """Output of :meth:`DiffIK.track` for one trajectory."""

    q: np.ndarray  # (L+1, 7), q0 first
    ee: np.ndarray  # (L+1, 3), achieved end-effector positions
    position_error: np.ndarray  # (L+1,), |ee - target| per state (m)
    orientation_error: np.ndarray  # (L+1,), angle to the target orientation (rad)
    within_limits: bool  # every state inside the joint limits minus the margin
    # smallest singular value of the site Jacobian at every configuration a QP solve started from and at the last
    # state (inf when the singularity damping is off): below IKConfig.singular_threshold the path entered the band
    min_sigma: float = float("inf")

    @property
    def max_error(self) -> float:
        """Largest end-effector position error over the trajectory (m)."""
        return float(self.position_error.max())


class DiffIK:
    """Differential IK on one private ``mink.Configuration`` (not thread-safe; one per worker)."""

    def __init__(self, config: IKConfig = IKConfig()):
        self.config = config
        self.model = load_fr3()
        self.configuration = mink.Configuration(self.model)
        self.frame_task = mink.FrameTask(
            EE_SITE, "site", position_cost=config.position_cost,
            orientation_cost=config.orientation_cost, lm_damping=config.lm_damping,
        )
        self.posture_task = mink.PostureTask(self.model, cost=config.posture_cost)
        self.v_max = config.velocity_fraction * FR3_MAX_JOINT_VELOCITY
        self.step_limit = _StepLimit(DOF)
        self.limits = [
            mink.ConfigurationLimit(self.model, min_distance_from_limits=config.limit_margin),
            self.step_limit,
        ]
        lo, hi = joint_limits()
        self.lower, self.upper = lo + config.limit_margin, hi - config.limit_margin
        self._site = self.model.site(EE_SITE).id
        self._min_sigma = np.inf  # smallest sigma the damping saw since track() started

    # -- helpers -------------------------------------------------------------------------------
    def _set(self, q: np.ndarray) -> None:
        self.configuration.update(np.asarray(q, dtype=np.float64))

    def _ee(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.configuration.data
        return d.site_xpos[self._site].copy(), d.site_xmat[self._site].reshape(3, 3).copy()

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector position (3,) and rotation matrix (3, 3) at ``q``."""
        self._set(q)
        return self._ee()

    def smallest_singular_value(self) -> float:
        """Smallest singular value of the 6x7 site Jacobian at the current configuration."""
        jac = self.configuration.get_frame_jacobian(EE_SITE, "site")[:, :DOF]
        return float(np.linalg.svd(jac, compute_uv=False)[-1])

    def _damping(self, robust: bool) -> float:
        cfg = self.config
        if not robust or cfg.singular_threshold <= 0:
            return cfg.damping
        sigma = self.smallest_singular_value()
        self._min_sigma = min(self._min_sigma, sigma)
        ratio = sigma / cfg.singular_threshold
        return cfg.damping + (cfg.singular_damping * (1.0 - ratio**2) if ratio < 1.0 else 0.0)

    def _step(self, target: mink.SE3, solves: int, bound: np.ndarray, robust: bool = False) -> None:
        """``solves`` QP solves towards ``target``; their summed joint motion stays within ``bound``.

        ``robust`` adds the singularity-robust damping (tracking uses it; static ``solve`` does not).
        """
        self.frame_task.set_target(target)
        self.step_limit.bound = bound
        self.step_limit.accumulated[:] = 0.0
        dt = self.config.dt  # only scales v = dq / dt; tasks and limits work on dq
        for _ in range(solves):
            v = mink.solve_ik(
                self.configuration, [self.frame_task, self.posture_task], dt,
                solver=self.config.solver, damping=self._damping(robust), limits=self.limits,
            )
            self.step_limit.accumulated += v * dt
            self.configuration.integrate_inplace(v, dt)

    def _within(self, q: np.ndarray) -> bool:
        return bool(np.all(q >= self.lower - 1e-9) and np.all(q <= self.upper + 1e-9))

    # -- public --------------------------------------------------------------------------------
    def track(self, q0: np.ndarray, positions: np.ndarray, rotation: np.ndarray | None = None) -> TrackResult:
        """Follow end-effector ``positions`` (L, 3), one per control step after ``q0``.

        The orientation target is ``rotation`` (3, 3), by default the orientation at ``q0``, or one
        per position (L, 3, 3); the posture task pulls towards ``q0``. Returns the joint trajectory
        (L+1, 7) and its errors.
        """
        q0 = np.asarray(q0, dtype=np.float64)
        positions = np.asarray(positions, dtype=np.float64)
        p0, r0 = self.pose(q0)
        rot = r0 if rotation is None else np.asarray(rotation, dtype=np.float64)
        each = rot.ndim == 3  # one orientation per position
        if each and rot.shape != (len(positions), 3, 3):
            raise ValueError(f"rotation must have shape (3, 3) or ({len(positions)}, 3, 3), got {rot.shape}")
        so3 = None if each else mink.SO3.from_matrix(rot)
        self.posture_task.set_target(q0)
        n = len(positions) + 1
        q = np.empty((n, DOF))
        ee = np.empty((n, 3))
        rots = np.empty((n, 3, 3))
        q[0], ee[0], rots[0] = q0, p0, r0
        targets = np.vstack([p0[None], positions])
        cfg = self.config
        bound = self.v_max * cfg.dt
        self._min_sigma = np.inf
        for k in range(1, n):
            goal = mink.SO3.from_matrix(rot[k - 1]) if each else so3
            target = mink.SE3.from_rotation_and_translation(goal, targets[k])
            self._step(target, cfg.substeps, bound, robust=True)
            q[k] = self.configuration.q[:DOF]
            ee[k], rots[k] = self._ee()
        perr = np.linalg.norm(ee - targets, axis=1)
        if each:
            goals = np.concatenate([r0[None], rot])
            oerr = np.arccos(np.clip((np.einsum("nij,nij->n", rots, goals) - 1.0) / 2.0, -1.0, 1.0))
        else:
            oerr = _angle_between(rots, rot)
        if cfg.singular_threshold > 0:  # the last state, which no solve starts from
            self._min_sigma = min(self._min_sigma, self.smallest_singular_value())
        return TrackResult(q, ee, perr, oerr, self._within(q), float(self._min_sigma))

    def solve(
        self, position: np.ndarray, rotation: np.ndarray, q_init: np.ndarray | None = None,
        posture: np.ndarray | None = None, iterations: int = 200, tol: float = 1e-5, max_step: float = 0.2,
    ) -> tuple[np.ndarray, float]:
        """Static IK: iterate from ``q_init`` (default home) to the pose (``position``, ``rotation``).

        The posture task pulls towards ``posture`` (default home). Each iteration moves every joint
        by at most ``max_step`` rad. Returns the joints (7,) and the final position error (m).
        """
        q = home_qpos() if q_init is None else np.asarray(q_init, dtype=np.float64)
        self._set(q)
        self.posture_task.set_target(home_qpos() if posture is None else posture)
        position = np.asarray(position, dtype=np.float64)
        target = mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(np.asarray(rotation)), position)
        err = np.inf
        bound = np.full(DOF, max_step)
        for _ in range(iterations):
            self._step(target, 1, bound)
            pos, rot = self._ee()
            err = float(np.linalg.norm(pos - position))
            if err < tol and _angle_between(rot, np.asarray(rotation)) < 10 * tol:
                break
        return self.configuration.q[:DOF].copy(), err

    def within_limits(self, q: np.ndarray) -> bool:
        """Whether every configuration in ``q`` (..., 7) lies inside the limits minus the margin."""
        return self._within(np.asarray(q))


def _angle_between(r_a: np.ndarray, r_b: np.ndarray) -> np.ndarray:
    """Geodesic angle (rad) between rotation matrices ``r_a`` (..., 3, 3) and ``r_b`` (3, 3)."""
    c = (np.einsum("...ij,ij->...", r_a, r_b) - 1.0) / 2.0  # trace(r_a^T r_b)
    return np.arccos(np.clip(c, -1.0, 1.0))


def ee_pose(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """End-effector position (3,) and rotation (3, 3) of one configuration via ``mj_kinematics``."""
    model = load_fr3()
    data = mujoco.MjData(model)
    data.qpos[:DOF] = q
    mujoco.mj_kinematics(model, data)
    sid = model.site(EE_SITE).id
    return data.site_xpos[sid].copy(), data.site_xmat[sid].reshape(3, 3).copy()
