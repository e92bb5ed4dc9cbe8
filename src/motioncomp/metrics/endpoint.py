"""End-point error of primitives with a known end: for a reach, the end effector's off-axis displacement.

A reach (``reach±x|y|z``, optionally scaled, e.g. ``reach+x*0.5``) moves the end effector along
one signed axis u by a drawn distance, so its end point lies on the line through the start along
u. With d = ee[-1] - ee[0], the along-axis length is ``d·u`` [m] (positive in the reach's
direction) and the off-axis error is ``|d - (d·u) u|`` [m]; demonstrations have about 0.
"""

from __future__ import annotations

import numpy as np

from motioncomp.data.primitives import AXES, Reach
from motioncomp.data.spec import parse_spec
from motioncomp.runtime.errors import MotioncompError


def reach_axis(spec: str | None) -> np.ndarray | None:
    """Unit vector (3,) of a pure reach spec (one part, one reach term); None for any other or unparsable spec."""
    if not spec:
        return None
    try:
        parsed = parse_spec(spec)
    except MotioncompError:
        return None
    if len(parsed.parts) != 1 or len(parsed.parts[0].terms) != 1:
        return None
    term = parsed.parts[0].terms[0]
    if not isinstance(term.primitive, Reach) or term.scale == 0:
        return None
    return np.eye(3)[AXES.index(term.primitive.axis)] * np.sign(term.primitive.sign)


def final_displacement(ee) -> np.ndarray:
    """End-effector displacement from the first to the last state, (N, 3) metres, of paths ``ee`` (N, L+1, 3)."""
    ee = np.asarray(ee, dtype=np.float64)
    if ee.ndim != 3 or ee.shape[-1] != 3 or ee.shape[1] < 2:
        raise MotioncompError(f"end-effector paths must have shape (N, L+1 >= 2, 3), got {ee.shape}")
    return ee[:, -1] - ee[:, 0]


def reach_endpoint_error(ee, spec: str | None) -> dict | None:
    """Per-trajectory ``off_axis`` and ``along`` [m] (each (N,)) of end-effector paths ``ee`` (N, L+1, 3).

    None when ``spec`` is not a pure reach (see :func:`reach_axis`).
    """
    axis = reach_axis(spec)
    if axis is None:
        return None
    d = final_displacement(ee)
    along = d @ axis
    off = np.linalg.norm(d - along[:, None] * axis, axis=1)
    return dict(off_axis=off, along=along)
