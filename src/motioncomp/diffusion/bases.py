"""Fixed linear bases that map a few coefficients per joint to the L displacements q_t - q0, t = 1..L.

Each function returns a matrix B of shape (L+1, K) over the states t = 0..L whose row 0 is all
zeros (the first state is q0 exactly), so a trajectory is q_t = q0 + (B c)_t for coefficients c
(K, dof). A linear map keeps composition meaningful: the sum of several policies' scores in c is
the score of the product of their densities in c, and the trajectories decode by one matrix
product.

- :func:`bspline_basis`: a clamped uniform cubic B-spline with K + 1 control points whose first is
  pinned at q0; the K columns are the remaining control points (minus q0). Its functions are
  non-negative and sum to one, so a curve lies in the convex hull of its control points: control
  points inside a joint box keep the whole trajectory inside it.
- :func:`sine_basis`: sin(π (k + 1/2) t / L), k = 0..K-1, which vanishes at t = 0 and leaves the
  end free (a DST-III basis).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from motioncomp.runtime.errors import MotioncompError

DEGREE = 3


def _check(horizon: int, k: int, k_min: int) -> None:
    if horizon < 1 or not k_min <= k <= horizon:
        raise MotioncompError(f"a basis needs 1 <= horizon and {k_min} <= coefficients <= horizon, got {horizon}, {k}")


def clamped_knots(n_ctrl: int, degree: int = DEGREE) -> np.ndarray:
    """Knot vector on [0, 1] of a clamped uniform B-spline with ``n_ctrl`` control points."""
    interior = np.linspace(0.0, 1.0, n_ctrl - degree + 1)[1:-1]
    return np.concatenate([np.zeros(degree + 1), interior, np.ones(degree + 1)])


def design_matrix(s: np.ndarray, knots: np.ndarray, degree: int = DEGREE) -> np.ndarray:
    """Dense B-spline design matrix (len(s), n_ctrl) at points s in [knots[0], knots[-1]].

    De Boor's recursion in the order of operations of ``scipy.interpolate.BSpline.design_matrix``, so the two are
    equal bit for bit (tests/test_representation.py); scipy.interpolate's import alone takes about a second.
    """
    n = len(knots) - degree - 1
    ell = np.clip(np.searchsorted(knots, s, side="right") - 1, degree, n - 1)  # knots[ell] <= s < knots[ell + 1]
    h = np.zeros((len(s), degree + 1))
    h[:, 0] = 1.0
    for j in range(1, degree + 1):
        hh = h[:, :j].copy()
        h[:, 0] = 0.0
        for m in range(1, j + 1):
            xb, xa = knots[ell + m], knots[ell + m - j]
            same = xb == xa
            w = np.where(same, 0.0, hh[:, m - 1] / np.where(same, 1.0, xb - xa))
            h[:, m - 1] += np.where(same, 0.0, w * (xb - s))
            h[:, m] = np.where(same, 0.0, w * (s - xa))
    out = np.zeros((len(s), n))
    out[np.arange(len(s))[:, None], ell[:, None] - degree + np.arange(degree + 1)[None]] = h
    return out


@lru_cache(maxsize=32)
def _bspline(horizon: int, k: int) -> np.ndarray:
    s = np.arange(horizon + 1) / horizon
    full = design_matrix(s, clamped_knots(k + 1), DEGREE)  # (L+1, k+1)
    full[0] = 0.0  # exactly: the clamped spline starts at the (pinned) first control point
    return full[:, 1:]


def bspline_basis(horizon: int, k: int) -> np.ndarray:
    """(L+1, k) basis of a clamped cubic B-spline with k free control points after the pinned q0 (a copy)."""
    _check(horizon, k, DEGREE)
    return _bspline(horizon, k).copy()


@lru_cache(maxsize=32)
def _sine(horizon: int, k: int) -> np.ndarray:
    t = np.arange(horizon + 1)[:, None] / horizon
    return np.sin(np.pi * (np.arange(k)[None] + 0.5) * t)


def sine_basis(horizon: int, k: int) -> np.ndarray:
    """(L+1, k) basis sin(π (j + 1/2) t / L), j = 0..k-1: zero at t = 0, free at t = L (a copy)."""
    _check(horizon, k, 1)
    return _sine(horizon, k).copy()


BASES = {"bspline": bspline_basis, "sine": sine_basis}


def basis(kind: str, horizon: int, k: int) -> np.ndarray:
    """The (L+1, k) matrix of basis ``kind`` (one of :data:`BASES`)."""
    if kind not in BASES:
        raise MotioncompError(f"unknown basis '{kind}' (valid: {', '.join(BASES)})")
    return BASES[kind](horizon, k)


def fit(B: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Least-squares coefficients c (N, k, dof) with B[1:] c ≈ dq (N, L, dof)."""
    return np.einsum("kl,nld->nkd", np.linalg.pinv(B[1:]), dq)
