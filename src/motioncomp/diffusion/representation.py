"""The coordinate system that every policy of a family shares: what the model sees and predicts.

Trajectories are modelled relative to the initial state, in units of ONE fixed constant
``scale`` (radians per unit) for all joints and all policies, in one of two kinds:

- ``delta_q``: the joint displacements x_t = (q_t - q0) / scale for t = 1..L, an (L, dof) array.
- ``bspline``: the control points of a clamped uniform cubic B-spline through the L+1 states,
  the first pinned at q0: x_k = (c_k - q0) / scale for the ``coeffs`` free ones, a (coeffs, dof)
  array, decoded by the fixed basis of ``motioncomp.diffusion.bases``. The first state is q0
  exactly, the decoded trajectory is smooth by construction (so is every composition, which sums
  scores in x), and the map x -> q is linear. Demonstrations are encoded by a least-squares fit.
  The default of new checkpoints; docs/history/benchmarks-log.md ("trajectory representations") compares the two.

Displacements rather than absolute angles, because the motions are defined relative to the start,
so the model learns the primitive and not the start distribution; one constant rather than
per-dataset statistics, because composition adds the ε of several policies in one space, which
only means something when their x coordinates coincide.

``DEFAULT_SCALE`` = 0.25 rad gives x unit RMS on the largest generated motions. The sampler
clips its x0 estimate to ±``clip_range`` (units of x); ``DEFAULT_CLIP`` = 8 (±2 rad about q0)
holds the largest displacement in the data with a margin and bounds a runaway sample. How both
were chosen: docs/measurements.md.
B-spline control points of the same demonstrations stay within ±6.2. :meth:`Representation.bounds`
gives the joint box in the same units, for a sampler that keeps its x0 estimates inside the
joint limits.

The conditioning input is (q0 - q_home) / ``obs_scale``: centred on the robot's ``home``
keyframe with a fixed 0.25 rad unit. It depends only on the robot, so every policy of a family
gets the same ``cond`` for the same q0, and unlike a joint-limit scaling (where the start region
spans ±0.05) it gives the model inputs of order one (std 0.2-0.9 over the start region).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from motioncomp.diffusion import bases
from motioncomp.diffusion.defaults import DEFAULT_KIND, KIND  # noqa: F401  (DEFAULT_KIND: importers read it here)
from motioncomp.runtime.errors import MotioncompError

BASIS_KINDS = tuple(bases.BASES)
KINDS = (KIND,) + BASIS_KINDS
DEFAULT_COEFFS = 12  # free control points per joint (13 with the pinned q0)
DEFAULT_SCALE = 0.25  # rad per unit of x
DEFAULT_CLIP = 8.0  # units of x
DEFAULT_OBS_SCALE = 0.25  # rad per unit of cond


def parse_kind(spec: str) -> tuple[str, int]:
    """``"delta_q"``, ``"bspline"`` or ``"bspline:K"`` (K free coefficients) -> (kind, coeffs); coeffs 0 for delta_q."""
    kind, _, k = spec.partition(":")
    if kind not in KINDS or (kind == KIND and k):
        raise MotioncompError(f"unknown representation '{spec}' (valid: {', '.join(KINDS)}, or KIND:COEFFS for "
                              f"{', '.join(BASIS_KINDS)})")
    if kind == KIND:
        return kind, 0
    try:
        return kind, int(k) if k else DEFAULT_COEFFS
    except ValueError:
        raise MotioncompError(f"representation '{spec}': the number of coefficients must be an integer") from None


def kind_spec(kind: str, coeffs: int) -> str:
    """The ``--representation`` value of (kind, coeffs): the inverse of :func:`parse_kind`."""
    return f"{kind}:{coeffs}" if coeffs else kind


def _like(a, x):
    """numpy array ``a`` as a tensor like ``x`` (dtype, device), or as float64 numpy when x is not a tensor."""
    if isinstance(x, torch.Tensor):
        return torch.as_tensor(a, dtype=x.dtype, device=x.device)
    return np.asarray(a, dtype=np.float64)


@dataclass(frozen=True)
class Representation:
    """Trajectory coordinates x (``kind``, see the module docstring) and the conditioning (q0 - q_home) / obs_scale.

    ``horizon`` (L) and ``coeffs`` are set for the basis kinds only (0 for ``delta_q``).
    """

    obs_center: tuple[float, ...]
    scale: float = DEFAULT_SCALE
    clip_range: float = DEFAULT_CLIP
    obs_scale: float = DEFAULT_OBS_SCALE
    kind: str = KIND
    horizon: int = 0
    coeffs: int = 0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise MotioncompError(f"unknown representation '{self.kind}' (valid: {', '.join(KINDS)})")
        if not (self.scale > 0 and self.clip_range > 0 and self.obs_scale > 0):
            raise MotioncompError(
                f"representation scale, clip_range and obs_scale must be > 0, got {self.scale}, {self.clip_range}, {self.obs_scale}")
        if len(self.obs_center) == 0 or not all(np.isfinite(self.obs_center)):
            raise MotioncompError("representation obs_center must be a non-empty list of finite numbers")
        if self.kind == KIND and (self.horizon or self.coeffs):
            raise MotioncompError("a delta_q representation takes no horizon or coeffs")
        if self.kind != KIND:
            bases.basis(self.kind, self.horizon, self.coeffs)  # checks horizon and coeffs

    @classmethod
    def for_robot(cls, scale: float = DEFAULT_SCALE, clip_range: float = DEFAULT_CLIP,
                  obs_scale: float = DEFAULT_OBS_SCALE, kind: str = KIND, horizon: int = 0) -> "Representation":
        """The FR3's representation (centre from the menagerie ``home`` keyframe); ``kind`` as in :func:`parse_kind`.

        The basis kinds need the trajectories' ``horizon`` L.
        """
        from motioncomp.robot.fr3 import home_qpos

        name, coeffs = parse_kind(kind)
        return cls(tuple(map(float, home_qpos())), float(scale), float(clip_range), float(obs_scale), name,
                   int(horizon) if coeffs else 0, coeffs)

    @property
    def dof(self) -> int:
        """Joints per state."""
        return len(self.obs_center)

    def rows(self, horizon: int) -> int:
        """Rows of x (the model's sequence length) for trajectories of ``horizon`` L steps."""
        if self.kind == KIND:
            return horizon
        if horizon != self.horizon:
            raise MotioncompError(f"this {self.kind} representation is for horizon {self.horizon}, not {horizon}")
        return self.coeffs

    def basis(self) -> np.ndarray:
        """The (L+1, coeffs) basis matrix of a basis kind (row 0 is zero)."""
        if self.kind == KIND:
            raise MotioncompError("a delta_q representation has no basis matrix")
        return bases.basis(self.kind, self.horizon, self.coeffs)

    def encode(self, q):
        """q (N, L+1, dof) with q0 first -> x (N, rows, dof); least squares for a basis. numpy or tensors."""
        if q.ndim != 3 or q.shape[-1] != self.dof or q.shape[1] < 2:
            raise MotioncompError(f"trajectories must have shape (N, L+1, {self.dof}), got {tuple(q.shape)}")
        dq = (q[:, 1:] - q[:, :1]) / self.scale
        if self.kind == KIND:
            return dq
        self.rows(q.shape[1] - 1)
        pinv = _like(np.linalg.pinv(self.basis()[1:]), dq)
        return pinv @ dq

    def decode(self, x, q0):
        """x (N, rows, dof) and q0 (N, dof) -> q (N, L+1, dof). numpy in -> numpy out, tensors -> tensors."""
        if x.ndim != 3 or x.shape[-1] != self.dof or (self.kind != KIND and x.shape[1] != self.coeffs):
            raise MotioncompError(f"x must have shape (N, {self.coeffs or 'L'}, {self.dof}), got {tuple(x.shape)}")
        if not isinstance(x, torch.Tensor):
            x = np.asarray(x, dtype=np.float64)
        q0 = _like(q0, x)
        dq = x if self.kind == KIND else _like(self.basis()[1:], x) @ x
        cat = torch.cat if isinstance(x, torch.Tensor) else np.concatenate
        return cat([q0[:, None], q0[:, None] + dq * self.scale], 1)

    def bounds(self, q0, lower, upper):
        """Per-element bounds (lo, hi), each (N, 1, dof) in units of x, that keep decoded states in [lower, upper].

        x inside them => every decoded state inside the joint box: exactly so for ``delta_q``; for a
        B-spline by the convex hull property (the bounds act on the control points, so they are
        sufficient, not necessary). q0 (N, dof); numpy or tensors (like q0). A sine basis has none.
        """
        if self.kind == "sine":
            raise MotioncompError("a sine representation has no per-coefficient joint bounds")
        q0 = q0 if isinstance(q0, torch.Tensor) else np.asarray(q0, dtype=np.float64)
        lower, upper = _like(lower, q0), _like(upper, q0)
        return ((lower - q0) / self.scale)[:, None], ((upper - q0) / self.scale)[:, None]

    def normalise_obs(self, q0):
        """q0 (..., dof) in radians -> the model's conditioning (q0 - q_home) / obs_scale."""
        return (q0 - _like(self.obs_center, q0)) / self.obs_scale

    def to_dict(self) -> dict:
        """JSON-ready; a delta_q representation writes exactly the keys it always did."""
        d = {"kind": self.kind, "scale": self.scale, "clip_range": self.clip_range,
             "obs_center": list(self.obs_center), "obs_scale": self.obs_scale}
        return d if self.kind == KIND else {**d, "horizon": self.horizon, "coeffs": self.coeffs}

    @classmethod
    def from_dict(cls, d: dict) -> "Representation":
        """The representation stored in a checkpoint (configs without ``horizon``/``coeffs`` are delta_q)."""
        try:
            return cls(tuple(float(v) for v in d["obs_center"]), float(d["scale"]), float(d["clip_range"]),
                       float(d["obs_scale"]), d["kind"], int(d.get("horizon", 0)), int(d.get("coeffs", 0)))
        except (KeyError, TypeError, ValueError) as e:
            raise MotioncompError(f"invalid representation config {d}: {e}") from None
