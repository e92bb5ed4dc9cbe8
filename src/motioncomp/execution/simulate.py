"""Run a commanded joint stream on the FR3 in MuJoCo physics, one step per control period, and record it."""

from __future__ import annotations

import time

import mujoco
import numpy as np

from motioncomp.execution.checks import contact_kinds
from motioncomp.scene.mjmodel import obstacle_contacts, scene_geoms
from motioncomp.execution.controller import ImpedanceController
from motioncomp.execution.rollout import Rollout
from motioncomp.robot.fr3 import DOF
from motioncomp.robot.timing import TimedTrajectory
from motioncomp.runtime.errors import MotioncompError

SETTLE_S = 0.2  # hold at the last reference state after the motion, part of the tracking record


def with_settle(ref: TimedTrajectory, settle_s: float, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reference q, q̇, q̈ with ``settle_s`` seconds of holding the last state appended."""
    if not (np.isfinite(settle_s) and settle_s >= 0):
        raise MotioncompError(f"the settle time must be >= 0 seconds, got {settle_s}")
    hold = int(round(settle_s / dt))
    zero = np.zeros((hold, ref.q.shape[1]))
    return (np.concatenate([ref.q, np.repeat(ref.q[-1:], hold, 0)]),
            np.concatenate([ref.qd, zero]), np.concatenate([ref.qdd, zero]))


def simulate(ref: TimedTrajectory, controller: ImpedanceController, settle_s: float = SETTLE_S) -> Rollout:
    """Execute ``ref`` (sampled at the model's timestep) from q_ref[0] at rest under ``controller``.

    Each step reads the state, applies the clipped controller torque as ``qfrc_applied`` and calls
    ``mj_step``; contacts are those ``mj_step`` detects at the step's start state. Extra model dofs
    (fingers) are held at their initial ``qpos0``.
    """
    model = controller.model
    dt = float(model.opt.timestep)
    if ref.q.ndim != 2 or ref.q.shape[1] != DOF:
        raise MotioncompError(f"a reference must have shape (K, {DOF}), got {ref.q.shape}")
    q_ref, qd_ref, qdd_ref = with_settle(ref, settle_s, dt)
    steps, nv = len(q_ref), model.nv
    data = mujoco.MjData(model)
    data.qpos[:DOF] = q_ref[0]
    data.qvel[:] = 0.0
    full_q, full_qd, full_qdd = model.qpos0.copy(), np.zeros(nv), np.zeros(nv)
    out = {k: np.zeros((steps, DOF)) for k in ("q", "qd", "tau")}
    flags = {k: np.zeros(steps, dtype=bool) for k in ("saturated", "self_contact", "floor_contact", "obstacle_contact")}
    obstacles = scene_geoms(model)
    start = time.perf_counter()
    for i in range(steps):
        full_q[:DOF], full_qd[:DOF], full_qdd[:DOF] = q_ref[i], qd_ref[i], qdd_ref[i]
        out["q"][i], out["qd"][i] = data.qpos[:DOF], data.qvel[:DOF]
        tau = controller.demand(data.qpos, data.qvel, full_q, full_qd, full_qdd)
        data.qfrc_applied[:], flags["saturated"][i] = controller.clip(tau)
        out["tau"][i] = tau[:DOF]
        mujoco.mj_step(model, data)
        if data.ncon:
            flags["self_contact"][i], flags["floor_contact"][i] = contact_kinds(model, data, obstacles)
            flags["obstacle_contact"][i] = bool(obstacles) and bool(obstacle_contacts(model, data, obstacles))
    wall = time.perf_counter() - start
    return Rollout(dt, q_ref, qd_ref, qdd_ref, out["q"], out["qd"], out["tau"], flags["saturated"],
                   flags["self_contact"], flags["floor_contact"], len(ref.q), wall,
                   flags["obstacle_contact"] if obstacles else None)
