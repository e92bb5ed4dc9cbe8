"""Demonstration quality: per-step jerk, IK chatter, and a jerk bound derived from the primitive.

A demonstration is the IK's answer to a task-space target path ``x*`` (the primitive's
displacement from the start, orientation held). :func:`jerk_bound` bounds its per-step jerk
``|Δ³q_k|`` by what that path implies in joint space plus what an IK that leaves a position
residual of at most ``ε`` per step may add, both mapped through the site Jacobian (derivation:
docs/demo-quality.md):

    B_k = (1 + H δ / σ) · max_{k-1..k+1} |Δ³q̂| + 8 ε / σ

* ``q̂``: the primitive's own joint path, the first-order (midpoint pseudo-inverse) IK of the
  target increments ``Δx*`` integrated from the demonstration's ``q0``; it does not look at the
  demonstration's later states.
* ``σ``: the smallest singular value of the site Jacobian, ``H`` the geometric bound on its
  derivative (:mod:`motioncomp.robot.jacobian`), ``δ`` the distance |q - q̂|; all over the four
  states of step k. The factor (1 + Hδ/σ) is the relative change of the pseudo-inverse between q̂ and q.
* ``ε``: the IK's position residual per step (``STEP_RESIDUAL``); a residual that stays within ε
  changes its third difference by at most 8ε (and stands for the QP's tolerance).

The IK takes the same number of QP solves on every step (``IKConfig.substeps``), so the posture
task's pull in the Jacobian's null space is reduced by the same fraction on every step and adds
no jump of its own.

Joint motion that the target path does not explain is IK error; near a singularity (small σ)
the bound loosens, so demonstrations that come closer than ``SINGULAR_FLOOR`` are rejected. :func:`chatter` spots it directly (a joint's
step alternating in sign on consecutive steps at more than ``amplitude``).
"""

from __future__ import annotations

import numpy as np

from motioncomp.robot.jacobian import JacobianTerms, SiteJacobian

CHATTER_AMPLITUDE = 2e-3  # rad per step; smooth motion cannot flip sign twice in a row at this size
CHATTER_FLIPS = 2  # consecutive sign flips of one joint's step
SINGULAR_FLOOR = 0.01  # smallest singular value of the site Jacobian a demonstration may reach
STEP_RESIDUAL = 1e-4  # m: the IK's per-step position residual the jerk bound allows for (ε)
# the first five come from the checks here and in the generator; singular_band (the tracking entered the IK's
# damping band, data.generate) is tested last, on draws that pass the others
REASONS = ("tracking_error", "joint_limits", "near_singular", "ik_chatter", "jerk_bound", "singular_band")


def jerk_norms(q: np.ndarray) -> np.ndarray:
    """Per-step jerk |Δ³q| (Euclidean norm over joints) of trajectories ``q`` (..., L+1, dof): (..., L-2)."""
    return np.linalg.norm(np.diff(np.asarray(q, dtype=np.float64), 3, axis=-2), axis=-1)


def chatter(q: np.ndarray, amplitude: float = CHATTER_AMPLITUDE, flips: int = CHATTER_FLIPS) -> np.ndarray:
    """Whether each trajectory in ``q`` (..., L+1, dof) chatters: some joint's step changes sign on
    ``flips`` consecutive steps, every one of those steps larger than ``amplitude`` (rad)."""
    dq = np.diff(np.asarray(q, dtype=np.float64), axis=-2)
    big = np.abs(dq) > amplitude
    flip = (np.sign(dq[..., 1:, :]) != np.sign(dq[..., :-1, :])) & big[..., 1:, :] & big[..., :-1, :]
    run = np.zeros(flip.shape[:-2] + flip.shape[-1:], dtype=np.int64)
    longest = np.zeros_like(run)
    for k in range(flip.shape[-2]):
        run = np.where(flip[..., k, :], run + 1, 0)
        longest = np.maximum(longest, run)
    return longest.max(axis=-1) >= flips


def reference_path(q0: np.ndarray, targets: np.ndarray, jac: SiteJacobian) -> np.ndarray:
    """The primitive's joint path from ``q0``: midpoint pseudo-inverse steps along the increments of
    ``targets`` (L+1, 3), orientation held. Returns (L+1, dof)."""
    steps = np.diff(np.asarray(targets, dtype=np.float64), axis=0)
    q = [np.asarray(q0, dtype=np.float64)]
    for dx in steps:
        twist = np.r_[dx, 0.0, 0.0, 0.0]
        v = jac.min_norm_step(q[-1], twist)
        q.append(q[-1] + jac.min_norm_step(q[-1] + v / 2, twist))
    return np.stack(q)


def _window(x: np.ndarray, size: int, fn) -> np.ndarray:
    """``fn`` over every window of ``size`` consecutive entries of ``x`` (n,): (n - size + 1,)."""
    return fn(np.lib.stride_tricks.sliding_window_view(x, size), axis=-1)


def jerk_bound(q: np.ndarray, targets: np.ndarray, jac: SiteJacobian,
               terms: JacobianTerms | None = None) -> np.ndarray:
    """Per-step jerk bound B_k (L-2,) for a demonstration ``q`` (L+1, 7) of target path ``targets``
    (L+1, 3) that holds the orientation at ``q[0]`` (module docstring)."""
    q = np.asarray(q, dtype=np.float64)
    t = jac.terms(q) if terms is None else terms
    q_ref = reference_path(q[0], targets, jac)
    sigma = _window(t.sigma, 4, np.min)
    curv = _window(t.curvature, 4, np.max)
    delta = _window(np.linalg.norm(q - q_ref, axis=1), 4, np.max)
    ref = jerk_norms(q_ref)
    ref = np.maximum(ref, np.maximum(np.r_[0.0, ref[:-1]], np.r_[ref[1:], 0.0]))
    return (1.0 + curv * delta / sigma) * ref + 8.0 * STEP_RESIDUAL / sigma


def rejection_reason(q: np.ndarray, targets: np.ndarray, jac: SiteJacobian, singular_floor: float = SINGULAR_FLOOR) -> str | None:
    """Why demonstration ``q`` (L+1, 7) of ``targets`` (L+1, 3) is not clean, or None when it is:
    ``near_singular`` (σ below ``singular_floor``), ``ik_chatter`` or ``jerk_bound``."""
    t = jac.terms(q)
    if t.sigma.min() < singular_floor:
        return "near_singular"
    if chatter(q):
        return "ik_chatter"
    if len(q) >= 4 and np.any(jerk_norms(q) > jerk_bound(q, targets, jac, t)):
        return "jerk_bound"
    return None
