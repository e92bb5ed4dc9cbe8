"""Executing joint trajectories on the FR3 in MuJoCo physics, the way the robot's own controller would.

Each path is timed under the FR3's limits (toppra, then jerk-limited), run at 1 kHz under joint
impedance with inverse-dynamics feedforward, and checked for collisions, joint-limit margins,
torque saturation, jerk and end-effector tracking error.
"""

from motioncomp.execution.checks import TRACKING_TOLERANCE_M, check_rollout, configuration_contacts, contact_kinds
from motioncomp.execution.controller import (CONTROL_DT, FRANKA_DAMPING, FRANKA_STIFFNESS, ImpedanceController,
                                             physics_model)
from motioncomp.execution.execute import ExecutionResult, execute_trajectories, format_summary, summarize
from motioncomp.execution.reference import jerk_limited, jerk_window, reference, stream_jerk
from motioncomp.execution.results import execute_file, load_result, save_result
from motioncomp.execution.rollout import Rollout
from motioncomp.execution.simulate import SETTLE_S, simulate

__all__ = [
    "CONTROL_DT", "FRANKA_DAMPING", "FRANKA_STIFFNESS", "SETTLE_S", "TRACKING_TOLERANCE_M",
    "ExecutionResult", "ImpedanceController", "Rollout", "check_rollout", "configuration_contacts",
    "contact_kinds", "execute_file", "execute_trajectories", "format_summary", "jerk_limited", "jerk_window", "load_result",
    "physics_model", "reference", "save_result", "simulate", "stream_jerk", "summarize",
]
