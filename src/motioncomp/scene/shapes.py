"""The obstacles of a scene (spheres, oriented boxes, capsules) and the scene itself, in the FR3 base frame (m).

Every shape checks its own numbers on construction (finite, positive sizes, a non-zero quaternion), so a
:class:`Scene` that exists is valid; the file format and its reader are in :mod:`motioncomp.scene.files`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from motioncomp.runtime.errors import MotioncompError

Vec3 = tuple[float, float, float]


def number(value, what: str) -> float:
    """``value`` (a number or a numeric string) as a float; a boolean (JSON ``true`` is Python's 1) or anything else
    is a one-line error naming ``what``."""
    if isinstance(value, (bool, np.bool_)):
        raise MotioncompError(f"{what} must be a number, got {str(bool(value)).lower()}")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise MotioncompError(f"{what} must be a number, got {value!r}") from None


def vec(value, what: str, n: int = 3) -> tuple[float, ...]:
    """``value`` as ``n`` finite floats, or a one-line error naming ``what``."""
    try:
        if isinstance(value, (str, bytes, dict)) or any(isinstance(v, (bool, np.bool_)) for v in value):
            raise ValueError  # a string's characters, a dict's keys, JSON true (Python's 1) are no numbers
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError, OverflowError):
        raise MotioncompError(f"{what} must be {n} numbers, got {value!r}") from None
    if len(out) != n:
        raise MotioncompError(f"{what} must be {n} numbers, got {len(out)}")
    if not all(math.isfinite(v) for v in out):
        raise MotioncompError(f"{what} must be finite, got {list(out)}")
    return out


def positive(value, what: str) -> float:
    """``value`` as a finite float > 0, or a one-line error naming ``what``."""
    v = number(value, what)
    if not (math.isfinite(v) and v > 0):
        raise MotioncompError(f"{what} must be a finite positive number (metres), got {value!r}")
    return v


@dataclass(frozen=True)
class Sphere:
    """A ball of ``radius`` about ``center``."""

    center: Vec3
    radius: float
    name: str = ""
    kind = "sphere"

    def __post_init__(self):
        label = f"sphere {self.name}".strip()
        object.__setattr__(self, "center", vec(self.center, f"{label} center"))
        object.__setattr__(self, "radius", positive(self.radius, f"{label} radius"))


@dataclass(frozen=True)
class Box:
    """A box of ``half_extents`` about ``center``, turned by the unit quaternion ``quat`` (w, x, y, z)."""

    center: Vec3
    half_extents: Vec3
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    name: str = ""
    kind = "box"

    def __post_init__(self):
        label = f"box {self.name}".strip()
        object.__setattr__(self, "center", vec(self.center, f"{label} center"))
        he = vec(self.half_extents, f"{label} half_extents")
        object.__setattr__(self, "half_extents", tuple(positive(h, f"{label} half_extents") for h in he))
        q = np.array(vec(self.quat, f"{label} quat", 4))
        norm = float(np.linalg.norm(q))
        if norm < 1e-9:
            raise MotioncompError(f"{label} quat must be a non-zero quaternion (w, x, y, z), got {list(q)}")
        object.__setattr__(self, "quat", tuple(float(v) for v in q / norm))

    def rotation(self) -> np.ndarray:
        """The (3, 3) rotation matrix (world from box) of ``quat``."""
        w, x, y, z = self.quat
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


@dataclass(frozen=True)
class Capsule:
    """The points within ``radius`` of the segment from ``start`` to ``end``."""

    start: Vec3
    end: Vec3
    radius: float
    name: str = ""
    kind = "capsule"

    def __post_init__(self):
        label = f"capsule {self.name}".strip()
        object.__setattr__(self, "start", vec(self.start, f"{label} start"))
        object.__setattr__(self, "end", vec(self.end, f"{label} end"))
        object.__setattr__(self, "radius", positive(self.radius, f"{label} radius"))
        if np.allclose(self.start, self.end, atol=1e-9):
            raise MotioncompError(f"{label}: start and end coincide (use a sphere)")


Obstacle = Sphere | Box | Capsule
SHAPES = {"sphere": Sphere, "box": Box, "capsule": Capsule}


@dataclass(frozen=True)
class Scene:
    """Obstacles and an optional table plane at height ``table`` (m, z up); empty by default."""

    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)
    table: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        for o in self.obstacles:
            if not isinstance(o, (Sphere, Box, Capsule)):
                raise MotioncompError(f"a scene obstacle must be a sphere, box or capsule, got {type(o).__name__}")
        if self.table is not None:
            t = number(self.table, "table height")
            if not math.isfinite(t):
                raise MotioncompError(f"table height must be finite, got {self.table!r}")
            object.__setattr__(self, "table", t)

    @property
    def empty(self) -> bool:
        """True when the scene has neither obstacles nor a table."""
        return not self.obstacles and self.table is None

    def names(self) -> list[str]:
        """Each obstacle's name, or ``KIND_i`` (its index among all obstacles) where it has none."""
        return [o.name or f"{o.kind}_{i}" for i, o in enumerate(self.obstacles)]

    def merged(self, other: "Scene") -> "Scene":
        """This scene's obstacles followed by ``other``'s; ``other``'s table where it has one."""
        return Scene(self.obstacles + other.obstacles, other.table if other.table is not None else self.table)
