"""Joint-impedance control with inverse-dynamics feedforward, the way the FR3 tracks a joint trajectory.

τ = ID(q_ref, q̇_ref, q̈_ref) + K (q_ref − q) + D (q̇_ref − q̇), clipped to the torque limits, with
``mujoco.mj_inverse`` on a separate ``MjData`` holding the reference state for ID and the gains of
Franka's ``joint_impedance_control`` example. The torque is applied through ``qfrc_applied``.

The menagerie model's position actuators (kp up to 4500, kv up to 450) are not the controller: in
``physics_model`` actuation is disabled in a copy of the scene, so ctrl has no effect and the joints
move only under the applied torque, gravity, contacts and the model's passive joint damping,
armature and friction loss (which ``mj_inverse`` includes in its feedforward).
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from motioncomp.robot.fr3 import DOF, SCENE_ENTRY, load_fr3
from motioncomp.robot.limits import JointLimits
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.mjmodel import scene_model
from motioncomp.scene.shapes import Scene

CONTROL_DT = 1e-3  # s; the FR3's 1 kHz control rate
FRANKA_STIFFNESS = (600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0)  # Nm/rad
FRANKA_DAMPING = (50.0, 50.0, 50.0, 20.0, 20.0, 20.0, 10.0)  # Nm·s/rad


def physics_model(dt: float = CONTROL_DT, scene: Scene | None = None) -> mujoco.MjModel:
    """A copy of the menagerie FR3 scene (arm and floor, plus ``scene``'s obstacles and table when given)
    stepping at ``dt`` with its actuators disabled."""
    if not (np.isfinite(dt) and dt > 0):
        raise MotioncompError(f"the control period must be positive, got {dt}")
    model = copy.deepcopy(load_fr3(SCENE_ENTRY)) if scene is None or scene.empty else scene_model(scene)
    model.opt.timestep = dt
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    return model


class ImpedanceController:
    """Torque of the joint-impedance law with inverse-dynamics feedforward for one ``MjModel``.

    The first ``DOF`` degrees of freedom are the arm; any further ones (a gripper's fingers) are held
    at the reference the caller passes for them with joint 7's gains and no torque limit.
    """

    def __init__(self, model: mujoco.MjModel, limits: JointLimits,
                 stiffness: tuple[float, ...] = FRANKA_STIFFNESS, damping: tuple[float, ...] = FRANKA_DAMPING):
        if model.nq != model.nv or model.nv < DOF:
            raise MotioncompError(f"the controller needs a model of hinge joints with at least {DOF} dofs, "
                                  f"got nq={model.nq}, nv={model.nv}")
        if len(stiffness) != DOF or len(damping) != DOF:
            raise MotioncompError(f"stiffness and damping need {DOF} values each")
        extra = model.nv - DOF
        self.model = model
        self.stiffness = np.concatenate([stiffness, np.full(extra, stiffness[-1])])
        self.damping = np.concatenate([damping, np.full(extra, damping[-1])])
        self.torque_limit = np.concatenate([limits.torque, np.full(extra, np.inf)])
        self._ref = mujoco.MjData(model)

    def demand(self, q: np.ndarray, qd: np.ndarray, q_ref: np.ndarray, qd_ref: np.ndarray,
               qdd_ref: np.ndarray) -> np.ndarray:
        """The unclipped torque (nv,) for state (q, qd) tracking the reference (q_ref, qd_ref, qdd_ref)."""
        ref = self._ref
        ref.qpos[:] = q_ref
        ref.qvel[:] = qd_ref
        ref.qacc[:] = qdd_ref
        mujoco.mj_inverse(self.model, ref)
        return ref.qfrc_inverse + self.stiffness * (q_ref - q) + self.damping * (qd_ref - qd)

    def clip(self, tau: np.ndarray) -> tuple[np.ndarray, bool]:
        """``tau`` clipped to the torque limits, and whether any joint had to be clipped."""
        clipped = np.clip(tau, -self.torque_limit, self.torque_limit)
        return clipped, bool(np.any(np.abs(tau) > self.torque_limit))
