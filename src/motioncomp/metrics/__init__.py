"""Distances between sets of joint trajectories (MMD-FK and its ee-only and config-space baselines) and
per-trajectory smoothness and executability (jerk, time-optimal duration, joint limits, reach end points).

``evaluate_sets`` (comparison of two trajectory files, as used by ``motioncomp evaluate``) lives
in :mod:`motioncomp.metrics.evaluate`; :func:`smoothness_summary` (the set statistics and ratios that
``evaluate`` and the study report) in :mod:`motioncomp.metrics.summary`.
"""

from motioncomp.metrics.bootstrap import bootstrap_from_grams, mmd_bootstrap
from motioncomp.metrics.endpoint import reach_axis, reach_endpoint_error
from motioncomp.metrics.mmd import (
    DEFAULT_GAMMA,
    SHARP_GAMMA,
    check_joint_pair,
    check_trajectory_pair,
    comparison_protocol,
    fk_points,
    kernel_gram,
    mmd_config,
    mmd_ee,
    mmd_features,
    mmd_fk,
    mmd_fk_points,
    mmd_from_grams,
    shared_initial_fraction,
    shares_initial_states,
)
from motioncomp.metrics.smoothness import (
    joint_limit_violations,
    time_optimal_durations,
    trajectory_jerk,
    trajectory_peak_jerk,
)
from motioncomp.metrics.summary import set_summary, smoothness_summary

__all__ = [
    "DEFAULT_GAMMA",
    "SHARP_GAMMA",
    "bootstrap_from_grams",
    "check_joint_pair",
    "check_trajectory_pair",
    "comparison_protocol",
    "fk_points",
    "kernel_gram",
    "mmd_bootstrap",
    "mmd_config",
    "mmd_ee",
    "mmd_features",
    "mmd_fk",
    "mmd_fk_points",
    "mmd_from_grams",
    "shared_initial_fraction",
    "shares_initial_states",
    "joint_limit_violations",
    "reach_axis",
    "reach_endpoint_error",
    "set_summary",
    "smoothness_summary",
    "time_optimal_durations",
    "trajectory_jerk",
    "trajectory_peak_jerk",
]
