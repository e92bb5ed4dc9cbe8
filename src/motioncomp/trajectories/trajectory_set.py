"""The trajectory set: joint trajectories with their end-effector paths, labels and metadata.

End-effector paths of joint trajectories come from :func:`end_effector_paths`, the one
forward-kinematics call site for trajectory sets.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories.checks import joint_limit_excess, q0_array_error, real_array


def end_effector_paths(q: np.ndarray) -> np.ndarray:
    """End-effector positions (..., 3) float64 of joint configurations q (..., dof), by the robot's forward kinematics."""
    from motioncomp.robot.kinematics import default_fk  # lazy: loads the robot model

    return np.asarray(default_fk().ee(q), dtype=np.float64)


@dataclass
class TrajectorySet:
    """Joint trajectories with their end-effector paths, labels and free-form metadata."""

    q: np.ndarray  # (N, L+1, dof), q0 first
    ee: np.ndarray | None = None  # (N, L+1, 3)
    label: np.ndarray | None = None  # (N,)
    params: np.ndarray | None = None  # (N, P), primitive parameters, NaN where unused
    meta: dict = field(default_factory=dict)

    @classmethod
    def from_joints(cls, q: np.ndarray, label: np.ndarray | None = None, params: np.ndarray | None = None,
                    meta: dict | None = None) -> "TrajectorySet":
        """A set of joint trajectories q (N, L+1, dof) with ``ee`` computed by :func:`end_effector_paths`."""
        return cls(q=q, ee=end_effector_paths(q), label=label, params=params, meta=dict(meta or {}))

    def ee_paths(self) -> np.ndarray:
        """End-effector paths (N, L+1, 3): the stored ``ee``, else computed from ``q`` once and stored."""
        if self.ee is None:
            self.ee = end_effector_paths(self.q)
        return self.ee

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def horizon(self) -> int:
        """Number of steps L after the initial state."""
        return int(self.q.shape[1]) - 1

    @property
    def q0(self) -> np.ndarray:
        """Initial joint states, (N, dof)."""
        return self.q[:, 0]

    def outside_limits(self) -> tuple[int, float]:
        """(number of trajectories that leave the FR3's joint limits, largest excess in rad)."""
        return joint_limit_excess(self.q)

    def subset(self, index: np.ndarray) -> "TrajectorySet":
        """The trajectories at ``index`` (indices or a boolean mask), with a copy of the metadata whose ``n``
        (when recorded) counts the subset."""
        pick = lambda a: None if a is None else a[index]  # noqa: E731
        q = self.q[index]
        meta = dict(self.meta) | ({"n": len(q)} if "n" in self.meta else {})
        return TrajectorySet(q, pick(self.ee), pick(self.label), pick(self.params), meta)


def load_q0_array(path: Path, what: str, dof: int) -> np.ndarray:
    """Initial states (n, dof) float64 from a ``.npy`` array of shape (n, dof) or (dof,); ``what`` names the file
    in the one-line errors (missing, corrupt, wrong shape)."""
    path = Path(path)
    if not path.is_file():
        raise MotioncompError(f"{what} not found: {path}")
    try:
        q0 = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as e:
        raise q0_array_error(path, what, e) from None
    if not isinstance(q0, np.ndarray):  # an .npz archive under a .npy name
        q0.close()
        raise MotioncompError(f"{what} {path} is an .npz archive, not a .npy array")
    q0 = real_array(q0, f"{what} {path}")
    if q0.ndim == 1:
        q0 = q0[None]
    if q0.ndim != 2 or q0.shape[1] != dof or q0.shape[0] == 0:
        raise MotioncompError(f"{what} {path} must hold q0 of shape (m, {dof}) or ({dof},), got {q0.shape}")
    if not np.isfinite(q0).all():
        raise MotioncompError(f"{what} {path} contains NaN or inf")
    return q0
