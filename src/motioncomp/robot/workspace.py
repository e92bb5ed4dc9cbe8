"""The shared start distribution: random initial joint states with the gripper pointing down.

The end-effector start is uniform in ``START_BOX`` (metres, world frame, robot base at the
origin, x forward, z up). The box sits lower and closer to the base than the home pose
(x = 0.55, z = 0.62), from which a 25 cm reach along +x runs into the outstretched-arm limit.
It was chosen from a grid scan of the tracking error of every reach (25 cm) and circle (10 cm
radius) from each start: further out, +x reaches and +x/+z circles fail; closer in or lower,
-x reaches and xz circles fold the elbow into its limit. Measured with n = 100 per primitive
(``motioncomp.bench.data.bench_rejection_rates``) the rejection rate is 0% for every primitive
except ``reach+x`` (2%). The orientation is the home orientation (gripper down, hand yawed
45 deg) turned by a random rotation vector uniform in [-ORIENTATION_NOISE, ORIENTATION_NOISE]^3
rad. The joints come from posture-regularised IK started at home.

Every policy family shares this distribution (``motioncomp.data.generate`` uses it).
"""

from __future__ import annotations

import numpy as np

from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.ik import DiffIK
from motioncomp.runtime.errors import MotioncompError

START_BOX = ((0.40, 0.50), (-0.20, 0.20), (0.45, 0.55))  # (x, y, z) ranges in metres
ORIENTATION_NOISE = np.deg2rad(3.0)  # rad, per rotation-vector component
SOLVE_TOL = 1e-4  # m; a start solved less accurately than this is redrawn
MAX_DRAWS = 20


def home_rotation(ik: DiffIK | None = None) -> np.ndarray:
    """End-effector rotation matrix at the home keyframe (gripper down)."""
    ik = DiffIK() if ik is None else ik
    return ik.pose(home_qpos())[1]


def _rotvec_to_matrix(w: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(w)
    if angle < 1e-12:
        return np.eye(3)
    k = w / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx @ kx


def random_start_pose(rng: np.random.Generator, r_home: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A start position (3,) uniform in ``START_BOX`` and a rotation (3, 3) near ``r_home``."""
    lo, hi = np.array(START_BOX).T
    pos = lo + (hi - lo) * rng.random(3)
    w = rng.uniform(-ORIENTATION_NOISE, ORIENTATION_NOISE, size=3)
    return pos, _rotvec_to_matrix(w) @ r_home


def random_initial_state(rng: np.random.Generator, ik: DiffIK | None = None) -> np.ndarray:
    """One initial joint state (7,) drawn from the start distribution (IK from home)."""
    ik = DiffIK() if ik is None else ik
    r_home = home_rotation(ik)
    for _ in range(MAX_DRAWS):
        pos, rot = random_start_pose(rng, r_home)
        q, err = ik.solve(pos, rot)
        if err < SOLVE_TOL and ik.within_limits(q):
            return q
    raise MotioncompError(f"could not solve IK for a start pose in {START_BOX} after {MAX_DRAWS} draws")


def random_initial_states(n: int, rng: np.random.Generator, ik: DiffIK | None = None) -> np.ndarray:
    """``n`` initial joint states (n, 7) from the start distribution, drawn in order from ``rng``."""
    if n <= 0:
        raise MotioncompError(f"n must be positive, got {n}")
    ik = DiffIK() if ik is None else ik
    return np.stack([random_initial_state(rng, ik) for _ in range(n)])
