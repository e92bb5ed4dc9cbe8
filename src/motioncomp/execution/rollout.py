"""The record of one simulated execution: the commanded reference and the measured state at every control step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Rollout:
    """One simulated execution, T control steps of ``dt``: the reference and the state at each step's start.

    ``q_ref``, ``qd_ref``, ``qdd_ref``, ``q``, ``qd``, ``tau`` (the demanded, unclipped torque) are
    (T, 7); ``saturated``, ``self_contact``, ``floor_contact`` (and ``obstacle_contact``, None without a
    scene) are (T,) booleans; ``motion_steps``
    counts the steps before the settle hold; ``wall_s`` is the wall-clock time of the physics loop.
    """

    dt: float
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_ref: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    saturated: np.ndarray
    self_contact: np.ndarray
    floor_contact: np.ndarray
    motion_steps: int
    wall_s: float
    obstacle_contact: np.ndarray | None = None

    @property
    def steps(self) -> int:
        """Number of control steps T, settle hold included."""
        return len(self.q)
