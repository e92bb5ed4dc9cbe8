"""The FR3's joint limits: position from the menagerie model, velocity, acceleration, jerk and torque from Franka.

Velocity, acceleration, jerk and torque limits are those of Franka's FR3 datasheet as libfranka
publishes them (``franka::Robot`` limits for the FR3, "Robot and interface specifications"):
the same numbers the FR3's own controller enforces. Position limits are read from the
menagerie MJCF (its joint ``range``), which follows the same datasheet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motioncomp.runtime.errors import MotioncompError

# Relative slack on a velocity, acceleration or jerk limit, for float rounding only; the one tolerance of
# execute's checks, export's and the retiming of motioncomp.execution.reference.
LIMIT_TOLERANCE = 1e-9
SOURCE = "Franka FR3 datasheet / libfranka robot limits (velocity, acceleration, jerk, torque); menagerie MJCF (position)"


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits of an arm, each a (dof,) array in SI units (rad, rad/s, rad/s², rad/s³, Nm)."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    torque: np.ndarray
    source: str = SOURCE

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.velocity)

    def scaled(self, speed: float) -> "JointLimits":
        """The limits of the same motion run ``speed`` times faster: velocity × s, acceleration × s², jerk × s³."""
        if not (np.isfinite(speed) and speed > 0):
            raise MotioncompError(f"speed must be a positive number, got {speed}")
        with np.errstate(over="ignore", under="ignore"):
            s = np.float64(speed)
            v, a, j = self.velocity * s, self.acceleration * s**2, self.jerk * s**3
        if not all(np.isfinite(x).all() and (x > 0).all() for x in (v, a, j)):
            raise MotioncompError(f"speed {speed} scales the limits out of floating-point range (velocity x speed, "
                                  "acceleration x speed^2, jerk x speed^3)")
        return JointLimits(self.lower, self.upper, v, a, j, self.torque, self.source)

    def margin(self, q: np.ndarray) -> np.ndarray:
        """Smallest distance [rad] of each configuration in ``q`` (..., dof) to its joint range; < 0 when outside."""
        q = np.asarray(q, dtype=np.float64)
        return np.minimum(q - self.lower, self.upper - q).min(axis=-1)


FR3_VELOCITY = (2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26)  # rad/s
FR3_ACCELERATION = (10.0,) * 7  # rad/s²
FR3_JERK = (5000.0,) * 7  # rad/s³
FR3_TORQUE = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)  # Nm


def fr3_limits() -> JointLimits:
    """The FR3's limits: position range from the menagerie model, the rest from Franka's datasheet."""
    from motioncomp.robot.fr3 import joint_limits

    lo, hi = joint_limits()
    return JointLimits(lo, hi, np.array(FR3_VELOCITY), np.array(FR3_ACCELERATION), np.array(FR3_JERK),
                       np.array(FR3_TORQUE))
