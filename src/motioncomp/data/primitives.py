"""Task-space motion primitives: end-effector displacements from the start position over s in [0, 1].

Every primitive maps normalised time ``s`` (0 at q0, 1 at the end of the horizon) to a
displacement (len(s), 3) in metres, in the world frame, with ``displacement(0) = 0``; the
orientation is held at its initial value by the IK. Parameters are drawn uniformly from
documented ranges, one draw per demonstration.

Names (``primitive_names()`` lists them all):

* ``reach±x|y|z``: a minimum-jerk move of ``distance`` in [0.15, 0.25] m along the signed axis.
* ``circle-yz|xz|xy[@±axis]``: one full circle of ``radius`` in [0.05, 0.10] m in the named plane,
  starting and ending at the start point. Its centre lies at distance ``radius`` from the start
  along the suffix's in-plane direction (default: the plane's first axis, positive, so
  ``circle-yz`` is ``circle-yz@+y``). The point travels in the sense that turns the plane's
  first axis towards its second (counter-clockwise seen from the tip of first x second, e.g.
  from +x for yz, from -y for xz, from +z for xy). The phase follows a minimum-jerk profile, so
  the speed is zero at both ends.
* ``shake±x|y|z``: 3 cycles of a sine of ``amplitude`` in [0.01, 0.03] m along the axis.
* ``oscillate±x|y|z``: 1.5 cycles of a sine of ``amplitude`` in [0.04, 0.08] m along the axis.
  For both, the sign is the direction of the first half-cycle (``shake-x`` is ``shake+x``
  mirrored), and a flat-top envelope with minimum-jerk ramps over the first and last 15% of s
  makes the velocity zero at both ends; the motion returns to the start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motioncomp.runtime.errors import MotioncompError

AXES = "xyz"
PLANES = ("yz", "xz", "xy")
RAMP = 0.15  # fraction of s over which shake/oscillate envelopes rise and fall


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile 10s^3 - 15s^4 + 6s^5: 0 -> 1 with zero velocity and acceleration at the ends."""
    s = np.clip(np.asarray(s, dtype=np.float64), 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def flat_top(s: np.ndarray, ramp: float = RAMP) -> np.ndarray:
    """1 in the middle, rising and falling with minimum-jerk ramps over ``ramp`` at either end."""
    s = np.asarray(s, dtype=np.float64)
    return min_jerk(s / ramp) * min_jerk((1.0 - s) / ramp)


def _unit(axis: str, sign: float = 1.0) -> np.ndarray:
    e = np.zeros(3)
    e[AXES.index(axis)] = sign
    return e


@dataclass(frozen=True)
class Primitive:
    """Base class: a named displacement family with uniformly sampled parameters."""

    @property
    def name(self) -> str:
        raise NotImplementedError

    @property
    def param_ranges(self) -> dict[str, tuple[float, float]]:
        """Parameter name -> (low, high), sampled uniformly."""
        raise NotImplementedError

    @property
    def param_names(self) -> list[str]:
        return list(self.param_ranges)

    def sample_params(self, rng: np.random.Generator) -> np.ndarray:
        """One parameter vector, uniform in ``param_ranges``."""
        lo, hi = np.array(list(self.param_ranges.values())).T
        return lo + (hi - lo) * rng.random(len(lo))

    def displacement(self, s: np.ndarray, params: np.ndarray) -> np.ndarray:
        """End-effector displacement (len(s), 3) in metres at normalised times ``s``."""
        raise NotImplementedError

    def describe(self) -> dict:
        """JSON-ready description: name, class, parameter ranges."""
        return {"name": self.name, "kind": type(self).__name__.lower(),
                "param_ranges": {k: list(v) for k, v in self.param_ranges.items()}}


@dataclass(frozen=True)
class Reach(Primitive):
    """Minimum-jerk straight move along a signed axis."""

    axis: str
    sign: float
    distance: tuple[float, float] = (0.15, 0.25)

    @property
    def name(self) -> str:
        return f"reach{'+' if self.sign > 0 else '-'}{self.axis}"

    @property
    def param_ranges(self) -> dict[str, tuple[float, float]]:
        return {"distance": self.distance}

    def displacement(self, s: np.ndarray, params: np.ndarray) -> np.ndarray:
        return params[0] * min_jerk(s)[:, None] * _unit(self.axis, self.sign)


@dataclass(frozen=True)
class Circle(Primitive):
    """One full circle in a coordinate plane, centre on the ``toward`` side of the start."""

    plane: str
    toward: str  # in-plane axis of the centre seen from the start, e.g. "+y"
    radius: tuple[float, float] = (0.05, 0.10)

    @property
    def name(self) -> str:
        return f"circle-{self.plane}@{self.toward}"

    @property
    def param_ranges(self) -> dict[str, tuple[float, float]]:
        return {"radius": self.radius}

    def displacement(self, s: np.ndarray, params: np.ndarray) -> np.ndarray:
        a, b = _unit(self.plane[0]), _unit(self.plane[1])
        u = _unit(self.toward[1], 1.0 if self.toward[0] == "+" else -1.0)  # start -> centre
        o = -u  # centre -> start
        o_perp = (o @ a) * b - (o @ b) * a  # o turned by +90 deg in the a -> b sense
        theta = 2.0 * np.pi * min_jerk(s)[:, None]
        r = params[0]
        return r * u + r * (np.cos(theta) * o + np.sin(theta) * o_perp)


@dataclass(frozen=True)
class Sway(Primitive):
    """Enveloped sine along a signed axis (``shake`` and ``oscillate``)."""

    kind: str  # "shake" or "oscillate"
    axis: str
    sign: float
    cycles: float
    amplitude: tuple[float, float]

    @property
    def name(self) -> str:
        return f"{self.kind}{'+' if self.sign > 0 else '-'}{self.axis}"

    @property
    def param_ranges(self) -> dict[str, tuple[float, float]]:
        return {"amplitude": self.amplitude}

    def displacement(self, s: np.ndarray, params: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=np.float64)
        wave = flat_top(s) * np.sin(2.0 * np.pi * self.cycles * s)
        return params[0] * wave[:, None] * _unit(self.axis, self.sign)

    def describe(self) -> dict:
        return {**super().describe(), "kind": self.kind, "cycles": self.cycles}


def _build_registry() -> dict[str, Primitive]:
    reg: dict[str, Primitive] = {}
    for axis in AXES:
        for sign in (1.0, -1.0):
            for p in (
                Reach(axis, sign),
                Sway("shake", axis, sign, cycles=3.0, amplitude=(0.01, 0.03)),
                Sway("oscillate", axis, sign, cycles=1.5, amplitude=(0.04, 0.08)),
            ):
                reg[p.name] = p
    for plane in PLANES:
        for axis in plane:
            for ch in "+-":
                p = Circle(plane, ch + axis)
                reg[p.name] = p
    return reg


_REGISTRY = _build_registry()


def primitive_names() -> list[str]:
    """Every canonical primitive name (circles with their ``@`` suffix)."""
    return list(_REGISTRY)


def valid_names_message() -> str:
    """A short human-readable list of the valid names, for error messages."""
    return ("reach+x reach-x reach+y reach-y reach+z reach-z, circle-yz circle-xz circle-xy "
            "(optional centre direction @+a/@-a along an in-plane axis, e.g. circle-yz@-z), "
            "shake+x ... shake-z, oscillate+x ... oscillate-z")


def get_primitive(name: str) -> Primitive:
    """The primitive called ``name``; ``circle-<plane>`` alone means ``@+<first axis>``."""
    name = name.strip()
    if name.startswith("circle-") and "@" not in name and name[7:] in PLANES:
        name = f"{name}@+{name[7]}"
    try:
        return _REGISTRY[name]
    except KeyError:
        raise MotioncompError(f"unknown primitive '{name}'; valid: {valid_names_message()}") from None
