"""Distances between sets of joint trajectories: MMD-FK and its ee-only and config-space baselines.

``evaluate_sets`` (comparison of two trajectory files, as used by ``motioncomp evaluate``) lives
in :mod:`motioncomp.metrics.evaluate`.
"""

from motioncomp.metrics.bootstrap import bootstrap_from_grams, mmd_bootstrap
from motioncomp.metrics.mmd import (
    DEFAULT_GAMMA,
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

__all__ = [
    "DEFAULT_GAMMA",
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
]
