"""Trajectory sets: the in-memory set, its on-disk format, the checks every read runs, and foreign-format readers."""

from motioncomp.trajectories.store import EPISODES_FILE, META_FILE, load_trajectories, save_trajectories
from motioncomp.trajectories.trajectory_set import TrajectorySet, end_effector_paths, load_q0_array

__all__ = ["EPISODES_FILE", "META_FILE", "TrajectorySet", "end_effector_paths", "load_q0_array",
           "load_trajectories", "save_trajectories"]
