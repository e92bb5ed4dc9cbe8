"""What makes an executed motion unsafe or inaccurate: collisions, limit margins, saturation, jerk, tracking."""

from __future__ import annotations

import mujoco
import numpy as np

from motioncomp.execution.reference import stream_jerk
from motioncomp.execution.rollout import Rollout
from motioncomp.robot.kinematics import default_fk
from motioncomp.robot.limits import LIMIT_TOLERANCE, JointLimits
from motioncomp.scene.mjmodel import contact_pairs

TRACKING_TOLERANCE_M = 5e-3  # largest end-effector tracking error of an executable motion
WORLD_BODY = 0  # the floor (and anything else fixed in the scene) belongs to the world body


def contact_kinds(model: mujoco.MjModel, data: mujoco.MjData, obstacles: dict[int, str] | None = None
                  ) -> tuple[bool, bool]:
    """Whether ``data``'s contacts include a self-collision (two non-adjacent robot bodies) and a floor one.

    A floor collision is a contact between a robot geom and a geom of the world body (the scene's
    floor); a self-collision is one between robot bodies that are not parent and child. Contacts with
    the geoms ``obstacles`` (a scene's, :func:`motioncomp.scene.mjmodel.scene_geoms`) are neither.
    """
    self_hit = floor_hit = False
    for g1, g2 in contact_pairs(data):
        if obstacles and (g1 in obstacles or g2 in obstacles):
            continue
        a, b = model.geom_bodyid[g1], model.geom_bodyid[g2]
        if (a == WORLD_BODY) != (b == WORLD_BODY):
            floor_hit = True
        elif a != WORLD_BODY and model.body_parentid[a] != b and model.body_parentid[b] != a:
            self_hit = True
    return self_hit, floor_hit


def configuration_contacts(model: mujoco.MjModel, q: np.ndarray) -> tuple[bool, bool]:
    """``contact_kinds`` for the arm resting at joint configuration ``q`` (7,)."""
    data = mujoco.MjData(model)
    data.qpos[: len(q)] = q
    mujoco.mj_forward(model, data)
    return contact_kinds(model, data)


def check_rollout(rollout: Rollout, limits: JointLimits, path_margin: float) -> dict:
    """Per-trajectory record of a rollout against the hardware ``limits`` (unscaled), with its failures.

    ``path_margin`` is the smallest joint-limit margin of the commanded path itself. The record holds
    ``duration``, ``track_max``/``track_mean`` [m] (end-effector distance between FK of the reference
    and of the simulated state, settle hold included), ``self_collision``, ``floor_collision``,
    ``limit_margin`` [rad] (simulated), ``peak_torque`` (7,) [Nm], ``torque_ratio`` (peak over limit),
    ``saturation`` (fraction of steps clipped), ``peak_jerk`` [rad/s³] of the command, ``executable``
    and ``reasons`` (why not, one string each).
    """
    fk = default_fk()
    err = np.linalg.norm(fk.ee(rollout.q_ref) - fk.ee(rollout.q), axis=-1)
    peak_tau = np.abs(rollout.tau).max(axis=0)
    rec = {
        "duration": (rollout.motion_steps - 1) * rollout.dt,
        "track_max": float(err.max()), "track_mean": float(err.mean()),
        "self_collision": bool(rollout.self_contact.any()), "floor_collision": bool(rollout.floor_contact.any()),
        "obstacle_collision": bool(rollout.obstacle_contact is not None and rollout.obstacle_contact.any()),
        "limit_margin": float(limits.margin(rollout.q).min()), "path_margin": float(path_margin),
        "peak_torque": peak_tau, "torque_ratio": float((peak_tau / limits.torque).max()),
        "saturation": float(rollout.saturated.mean()),
        "peak_jerk": float(stream_jerk(rollout.qdd_ref, rollout.dt).max()),
    }
    rec["reasons"] = failures(rec, float(limits.jerk.min()))
    rec["executable"] = not rec["reasons"]
    return rec


def failures(rec: dict, jerk_limit: float) -> list[str]:
    """Why the record ``rec`` of ``check_rollout`` is not executable: one "kind: detail" string per failure."""
    reasons = []
    if rec["path_margin"] < 0:
        reasons.append(f"path_outside_limits: by {-rec['path_margin']:.3g} rad")
    if rec["limit_margin"] < 0:
        reasons.append(f"motion_outside_limits: by {-rec['limit_margin']:.3g} rad")
    if rec["self_collision"]:
        reasons.append("self_collision: contact between non-adjacent links")
    if rec["floor_collision"]:
        reasons.append("floor_collision: contact with the floor")
    if rec.get("obstacle_collision"):
        reasons.append("obstacle_collision: contact with an obstacle of the scene")
    if rec["saturation"] > 0:
        reasons.append(f"torque_saturation: {rec['saturation']:.1%} of steps, peak {rec['torque_ratio']:.2f}x limit")
    if rec["peak_jerk"] > jerk_limit * (1 + LIMIT_TOLERANCE):
        reasons.append(f"jerk: peak {rec['peak_jerk']:.0f} rad/s^3 over {jerk_limit:.0f}")
    if not rec["track_max"] < TRACKING_TOLERANCE_M:
        reasons.append(f"tracking: {rec['track_max'] * 1e3:.2f} mm over {TRACKING_TOLERANCE_M * 1e3:.0f} mm")
    return reasons
