"""MMD-FK: the unbiased squared maximum mean discrepancy between sets of joint trajectories.

The kernel (Eq. 10-11 of Patil & Gopalan) compares trajectories through the paths that the
robot's control points trace in space::

    K_FK(x, x') = 1/M sum_m (1 + gamma/2 * ||FK_m(x) - FK_m(x')||^2)^-2

where ``FK_m(x)`` stacks the positions (metres) of control point ``m`` over all L+1 states, so
the squared distance is summed over the states. The same kernel on end-effector paths only
(:func:`mmd_ee`) or on the stacked joint vectors (:func:`mmd_config`, radians) gives the
task-space and configuration-space baselines. All three share :func:`kernel_gram` and
:func:`mmd_from_grams`.

``DEFAULT_GAMMA = 1`` per m^2 (per rad^2 for :func:`mmd_config`) separates repeat draws of one
primitive from different primitives best; ``SHARP_GAMMA = 100`` per m^2, reported beside it,
resolves centimetre differences between nearby paths. Scale gamma by about 65/(L+1) for other
horizons. How both were chosen: docs/measurements.md ("MMD-FK gamma").
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from motioncomp.runtime.errors import MotioncompError

DEFAULT_GAMMA = 1.0
SHARP_GAMMA = 100.0
_ROW_CHUNK = 2048  # rows of a Gram block; bounds temporary memory for large sets


def check_trajectory_pair(X, Y, event_ndim: int = 2, what: str = "trajectory sets") -> tuple[np.ndarray, np.ndarray]:
    """Both sets as float64 arrays of shape (m, ...) and (n, ...) with equal event shape, >= 2 each, finite."""
    out = []
    for name, A in (("X", X), ("Y", Y)):
        if hasattr(A, "detach"):
            A = A.detach().cpu().numpy()
        A = np.asarray(A, dtype=np.float64)
        if A.ndim != event_ndim + 1:
            raise MotioncompError(f"{what}: {name} must have {event_ndim + 1} dimensions, got shape {A.shape}")
        if A.shape[0] < 2:
            raise MotioncompError(f"{what}: {name} has {A.shape[0]} trajectories; MMD needs at least 2 per set")
        if not np.isfinite(A).all():
            raise MotioncompError(f"{what}: {name} contains NaN or inf")
        out.append(A)
    if out[0].shape[1:] != out[1].shape[1:]:
        raise MotioncompError(f"{what}: shapes differ, X {out[0].shape} vs Y {out[1].shape} (need equal L+1 and dof)")
    return out[0], out[1]


def sq_distances(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Squared Euclidean distances (a, b) between rows of A (a, D) and B (b, D).

    ``|a|^2 + |b|^2 - 2 a.b`` in float64, clamped at 0 against round-off.
    """
    d2 = A @ B.T
    d2 *= -2.0
    d2 += np.einsum("ad,ad->a", A, A)[:, None]
    d2 += np.einsum("bd,bd->b", B, B)[None, :]
    return np.maximum(d2, 0.0, out=d2)


def kernel_gram(FA: np.ndarray, FB: np.ndarray, gamma: float = DEFAULT_GAMMA) -> np.ndarray:
    """Kernel matrix (a, b) of K = 1/M sum_m (1 + gamma/2 d_m^2)^-2 for features FA (a, M, D), FB (b, M, D)."""
    if not gamma > 0:
        raise MotioncompError(f"gamma must be positive, got {gamma}")
    FA, FB = np.asarray(FA, dtype=np.float64), np.asarray(FB, dtype=np.float64)
    M = FA.shape[1]
    K = np.zeros((FA.shape[0], FB.shape[0]))
    for start in range(0, FA.shape[0], _ROW_CHUNK):
        rows = slice(start, start + _ROW_CHUNK)
        for m in range(M):
            d2 = sq_distances(FA[rows, m], FB[:, m])
            d2 *= 0.5 * gamma
            d2 += 1.0
            np.reciprocal(d2, out=d2)
            d2 *= d2
            K[rows] += d2
    K /= M
    return K


def mmd_from_grams(Kxx: np.ndarray, Kyy: np.ndarray, Kxy: np.ndarray) -> float:
    """Unbiased MMD^2 from the three kernel matrices; the within-set diagonals are left out."""
    m, n = Kxx.shape[0], Kyy.shape[0]
    within_x = (Kxx.sum() - np.trace(Kxx)) / (m * (m - 1))
    within_y = (Kyy.sum() - np.trace(Kyy)) / (n * (n - 1))
    return float(within_x + within_y - 2.0 * Kxy.mean())


def grams(FX: np.ndarray, FY: np.ndarray, gamma: float = DEFAULT_GAMMA) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Kxx, Kyy, Kxy)`` for features (m, M, D) and (n, M, D)."""
    return kernel_gram(FX, FX, gamma), kernel_gram(FY, FY, gamma), kernel_gram(FX, FY, gamma)


def mmd_features(FX: np.ndarray, FY: np.ndarray, gamma: float = DEFAULT_GAMMA) -> float:
    """Unbiased MMD^2 between feature sets FX (m, M, D) and FY (n, M, D)."""
    return mmd_from_grams(*grams(FX, FY, gamma))


def points_to_features(P: np.ndarray) -> np.ndarray:
    """FK points (N, L+1, M, 3) -> kernel features (N, M, 3(L+1)): each point's path stacked."""
    N, T, M, _ = P.shape
    return np.ascontiguousarray(P.transpose(0, 2, 1, 3)).reshape(N, M, T * 3)


def select_control_points(names: Sequence[str], control_points: Sequence[str] | None) -> list[int]:
    """Indices of ``control_points`` among ``names`` (all of them when None)."""
    if control_points is None:
        return list(range(len(names)))
    if isinstance(control_points, str):
        control_points = [control_points]
    unknown = [c for c in control_points if c not in names]
    if unknown or not control_points:
        raise MotioncompError(f"unknown control point(s) {unknown or '[]'}; valid: {', '.join(names)}")
    return [list(names).index(c) for c in control_points]


def fk_points(X, control_points: Sequence[str] | None = None, fk=None) -> np.ndarray:
    """FK control-point positions (..., L+1, M, 3) of joint trajectories, optionally a subset by name."""
    from motioncomp.robot.kinematics import default_fk

    fk = default_fk() if fk is None else fk
    P = fk.points(X)
    if control_points is not None:
        P = P[..., select_control_points(fk.control_point_names, control_points), :]
    return P


def mmd_fk_points(PX: np.ndarray, PY: np.ndarray, gamma: float = DEFAULT_GAMMA) -> float:
    """MMD-FK from precomputed control-point positions PX (m, L+1, M, 3) and PY (n, L+1, M, 3).

    Lets callers that compare many pairs of sets run FK once per set (see :func:`fk_points`).
    """
    PX, PY = check_trajectory_pair(PX, PY, event_ndim=3, what="FK points")
    if PX.shape[-1] != 3:
        raise MotioncompError(f"FK points: last axis must be 3 (xyz), got shape {PX.shape}")
    return mmd_features(points_to_features(PX), points_to_features(PY), gamma)


def check_joint_pair(X, Y, fk=None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`check_trajectory_pair` plus: the last axis holds the robot's joints (7 for the FR3)."""
    from motioncomp.robot.kinematics import default_fk

    X, Y = check_trajectory_pair(X, Y)
    nq = (default_fk() if fk is None else fk).nq
    if X.shape[-1] != nq:
        raise MotioncompError(f"joint trajectories must have {nq} joints per state, got shape {X.shape}")
    return X, Y


def mmd_fk(X, Y, gamma: float = DEFAULT_GAMMA, control_points: Sequence[str] | None = None, fk=None) -> float:
    """Unbiased MMD-FK^2 between joint trajectories X (m, L+1, 7) and Y (n, L+1, 7).

    ``control_points`` picks a subset of ``default_fk().control_point_names`` by name (default:
    all five, ee included). ``gamma`` is in 1/m^2; see the module docstring for the default.
    Sets that share initial states give a value biased low (it can be negative); see
    :func:`shares_initial_states`.
    """
    X, Y = check_joint_pair(X, Y, fk)
    return mmd_fk_points(fk_points(X, control_points, fk), fk_points(Y, control_points, fk), gamma)


def mmd_ee(X, Y, gamma: float = DEFAULT_GAMMA, fk=None) -> float:
    """Task-space baseline: the MMD-FK kernel on the end-effector path only."""
    from motioncomp.robot.fr3 import EE_SITE

    ee = EE_SITE if fk is None else fk.ee_site
    return mmd_fk(X, Y, gamma, control_points=[ee], fk=fk)


def mmd_config(X, Y, gamma: float = DEFAULT_GAMMA) -> float:
    """Configuration-space baseline: the same kernel on the stacked joint vectors (gamma in 1/rad^2)."""
    X, Y = check_trajectory_pair(X, Y)
    return mmd_features(X.reshape(len(X), 1, -1), Y.reshape(len(Y), 1, -1), gamma)


def _close_counts(A: np.ndarray, B: np.ndarray, atol: float) -> np.ndarray:
    """For each row of A, how many rows of B lie within ``atol`` (max-abs)."""
    counts = np.zeros(len(A), dtype=np.int64)
    for start in range(0, len(A), 256):
        block = np.abs(A[start : start + 256, None, :] - B[None, :, :]).max(-1) <= atol
        counts[start : start + 256] = block.sum(1)
    return counts


def shared_initial_fraction(X, Y, atol: float = 1e-9) -> float:
    """Fraction of X's initial states q0 that also occur (within ``atol``) among Y's."""
    x0, y0 = np.asarray(X, dtype=np.float64)[:, 0], np.asarray(Y, dtype=np.float64)[:, 0]
    return float((_close_counts(x0, y0, atol) > 0).mean())


def shares_initial_states(X, Y, atol: float = 1e-9) -> bool:
    """Whether X and Y start from the same multiset of initial states q0 (order free, within ``atol``).

    Such a "paired" comparison is biased low and can go negative; report it as protocol "paired".
    Multiplicities are compared per row (how many rows of X vs of Y lie within ``atol`` of it),
    which is exact when distinct states are more than ``atol`` apart.
    """
    x0, y0 = np.asarray(X, dtype=np.float64)[:, 0], np.asarray(Y, dtype=np.float64)[:, 0]
    if x0.shape != y0.shape:
        return False
    return bool(
        np.array_equal(_close_counts(x0, x0, atol), _close_counts(x0, y0, atol))
        and np.array_equal(_close_counts(y0, y0, atol), _close_counts(y0, x0, atol))
    )


def comparison_protocol(X, Y, atol: float = 1e-9) -> str:
    """``"paired"`` (the same multiset of initial states), ``"partly paired"`` (some shared, e.g. samples drawn
    at a subset of a dataset's own states) or ``"independent"`` (none shared). Sharing biases MMD low."""
    if shares_initial_states(X, Y, atol):
        return "paired"
    shared = max(shared_initial_fraction(X, Y, atol), shared_initial_fraction(Y, X, atol))
    return "partly paired" if shared > 0 else "independent"

