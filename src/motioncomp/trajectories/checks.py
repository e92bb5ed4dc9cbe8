"""What every command checks about a trajectory set when it is loaded, and about a q0 array file.

A set is rejected (one-line :class:`MotioncompError` naming the file and the field) when its
arrays are not real numbers of the documented shapes, hold NaN or inf, hold no trajectory, when
``label``/``params``/``ee`` do not have one row per trajectory, or when its metadata is not a JSON
object or contradicts the arrays (``n``, ``L``, ``robot.dof``). Joint limits are counted here
(:func:`joint_limit_excess`) and judged by each command: training data and initial states must lie
within them, analysis commands warn.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motioncomp.runtime.errors import MotioncompError

LIMIT_TOLERANCE = 1e-6  # rad


def real_array(a: np.ndarray, what: str) -> np.ndarray:
    """``a`` as float64 if it holds real numbers (bool, int or float); one-line error otherwise."""
    a = np.asarray(a)
    if a.dtype.kind not in "biuf":
        kind = {"c": "complex numbers", "U": "strings", "S": "bytes", "O": "Python objects"}.get(a.dtype.kind, a.dtype)
        raise MotioncompError(f"{what} must hold real numbers, not {kind}")
    return a.astype(np.float64, copy=False)


def _check_rows(name: str, a: np.ndarray | None, n: int, where: Path) -> None:
    if a is not None and (a.ndim == 0 or a.shape[0] != n):
        raise MotioncompError(f"{where}: '{name}' has {a.shape[0] if a.ndim else 'no'} rows for {n} trajectories")


def check_meta(meta, where: Path) -> dict:
    """``meta`` if it is a JSON object (dict); one-line error otherwise."""
    if meta is None:
        return {}
    if not isinstance(meta, dict):
        raise MotioncompError(f"{where}: metadata must be a JSON object, got {type(meta).__name__}")
    return meta


def check_set(q, ee, label, params, meta: dict, where: Path) -> None:
    """Shapes, values and metadata of a loaded set agree (see the module docstring)."""
    if q.ndim != 3:
        raise MotioncompError(f"{where}: 'q' must have shape (N, L+1, dof), got {q.shape}")
    n, states, dof = q.shape
    if n == 0 or states < 2 or dof == 0:
        raise MotioncompError(f"{where}: 'q' has shape {q.shape}: need at least one trajectory of 2 or more states")
    if not np.isfinite(q).all():
        raise MotioncompError(f"{where}: 'q' contains NaN or inf")
    if ee is not None and ee.shape != q.shape[:2] + (3,):
        raise MotioncompError(f"{where}: 'ee' has shape {ee.shape}, expected {q.shape[:2] + (3,)}")
    if ee is not None and not np.isfinite(ee).all():
        raise MotioncompError(f"{where}: 'ee' contains NaN or inf")
    _check_rows("label", label, n, where)
    _check_rows("params", params, n, where)
    if label is not None and label.dtype.kind not in "iu":
        raise MotioncompError(f"{where}: 'label' must hold integers, got {label.dtype}")
    robot = meta.get("robot")
    checks = (("n", meta.get("n"), n), ("L", meta.get("L"), states - 1),
              ("robot.dof", robot.get("dof") if isinstance(robot, dict) else None, dof))
    for field, stored, actual in checks:
        if stored is not None and stored != actual:
            raise MotioncompError(f"{where}: metadata {field}={stored} contradicts the arrays ({field}={actual})")


def joint_limit_excess(q: np.ndarray) -> tuple[int, float]:
    """(trajectories with a state outside the FR3's joint limits, the largest excess in rad) of q (N, L+1, 7)."""
    from motioncomp.robot.fr3 import DOF, joint_limits  # lazy: loads the robot model

    if q.shape[-1] != DOF:
        raise MotioncompError(f"trajectories have {q.shape[-1]} joints, the FR3 has {DOF}")
    lo, hi = joint_limits()
    excess = np.maximum(lo - q, q - hi).max(axis=-1)  # (N, L+1)
    per_traj = excess.max(axis=1)
    bad = per_traj > LIMIT_TOLERANCE
    return int(bad.sum()), float(max(per_traj.max(), 0.0))


def q0_array_error(path: Path, what: str, error: Exception) -> MotioncompError:
    """A one-line error for a file ``np.load`` could not read as an array (never suggest unpickling)."""
    text = str(error)
    if "pickle" in text or "Object arrays" in text:
        return MotioncompError(f"{what} {path} is not a .npy array of numbers")
    if isinstance(error, PermissionError):
        return MotioncompError(f"cannot read {what} {path}: permission denied")
    head = Path(path).read_bytes()[:6] if Path(path).is_file() else b""
    if not head.startswith(b"\x93NUMPY"):
        return MotioncompError(f"{what} {path} is not a .npy file (save it with numpy.save)")
    return MotioncompError(f"corrupt {what} {path}: {text.splitlines()[0] if text else type(error).__name__}")
