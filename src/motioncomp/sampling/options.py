"""Each sampler's options, declared once: a frozen dataclass per sampler, its fields' defaults and one-line docs.

Torch-free, so the registry can point at them and the CLI can turn them into flags (``--ula.mcmc-steps``,
``--smc.particles``, ...; field docstrings are the flags' help) and check them before torch is imported.
Construction checks every value that does not depend on the schedule (one-line ``MotioncompError``);
:meth:`SamplerOptions.resolve` fills in and checks the MCMC levels, whose default depends on T. The
resolved options, as ``dataclasses.asdict``, are what a trajectory set's metadata records. What the
defaults are and how they were chosen: docs/samplers.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import ClassVar, Literal

import numpy as np

from motioncomp.runtime.errors import MotioncompError


def check_positive(sampler: str, name: str, value, integer: bool = False, allow_zero: bool = False) -> None:
    """One-line error unless ``value`` is a finite number > 0 (>= 0 with ``allow_zero``; an int with ``integer``)."""
    ok_type = isinstance(value, (int, np.integer)) and not isinstance(value, bool) if integer else \
        isinstance(value, (int, float, np.number)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok_type or not (value >= 0 if allow_zero else value > 0):
        kind = "integer" if integer else "number"
        raise MotioncompError(f"{sampler} {name} must be a {'non-negative' if allow_zero else 'positive'} "
                              f"{kind}, got {value!r}")


def check_levels(sampler: str, levels, T: int, default_fraction: float) -> tuple[int, int]:
    """The MCMC levels (lo, hi) with 0 <= lo <= hi <= T-1; default (0, ceil(default_fraction·T) - 1)."""
    if levels is None:
        return 0, max(math.ceil(default_fraction * T) - 1, 0)
    lo, hi = int(levels[0]), int(levels[1])
    if not 0 <= lo <= hi <= T - 1:
        raise MotioncompError(f"{sampler} levels must satisfy 0 <= lo <= hi <= {T - 1}, got {levels}")
    return lo, hi


def check_moves(sampler: str, mcmc_steps, leapfrog, step_scale, damping) -> None:
    """One-line errors for bad underdamped-move options (counts >= 0 / > 0, step scale > 0, damping in [0, 1))."""
    check_positive(sampler, "mcmc_steps", mcmc_steps, integer=True, allow_zero=True)
    check_positive(sampler, "leapfrog", leapfrog, integer=True)
    check_positive(sampler, "step_scale", step_scale)
    check_positive(sampler, "damping", damping, allow_zero=True)
    if not damping < 1.0:
        raise MotioncompError(f"{sampler} damping must be in [0, 1), got {damping}")


@dataclass(frozen=True)
class SamplerOptions:
    """Base of the option dataclasses: ``SAMPLER`` names the sampler in errors; ``LEVEL_FRACTION`` (annealed
    samplers) gives the default MCMC levels, 0 to ceil(LEVEL_FRACTION·T) - 1."""

    SAMPLER: ClassVar[str] = "sampler"
    LEVEL_FRACTION: ClassVar[float | None] = None

    @classmethod
    def of(cls, options: Mapping):
        """The options ``options`` (a dict of field values) as this dataclass; one-line error for an unknown key."""
        names = [f.name for f in fields(cls)]
        bad = [k for k in options if k not in names]
        if bad:
            raise MotioncompError(f"{cls.SAMPLER} takes no option {', '.join(bad)} "
                                  f"(valid: {', '.join(names) or 'none'})")
        return cls(**options)

    def resolve(self, T: int):
        """A copy with the MCMC levels filled in for a schedule of T levels and checked against it."""
        if self.LEVEL_FRACTION is None:
            return self
        return replace(self, levels=check_levels(self.SAMPLER, self.levels, T, self.LEVEL_FRACTION))

    def mcmc_levels(self) -> tuple[int, int] | None:
        """(lo, hi) of the levels where MCMC moves run (after :meth:`resolve`), None when none run."""
        return self.levels if getattr(self, "mcmc_steps", 0) else None


@dataclass(frozen=True)
class DdpmOptions(SamplerOptions):
    """Ancestral reverse diffusion (--sampler ddpm) takes no options."""

    SAMPLER: ClassVar[str] = "ddpm"


@dataclass(frozen=True)
class DdimOptions(SamplerOptions):
    """DDIM on the trailing grid (--sampler ddim)."""

    SAMPLER: ClassVar[str] = "ddim"
    eta: float = 0.0
    """Noise scale in [0, 1]: 0 is deterministic given x_T, 1 DDPM-like."""

    def __post_init__(self):
        if not (isinstance(self.eta, (int, float)) and math.isfinite(self.eta) and 0.0 <= self.eta <= 1.0):
            raise MotioncompError(f"ddim eta must be in [0, 1], got {self.eta}")


@dataclass(frozen=True)
class UlaOptions(SamplerOptions):
    """Annealed unadjusted Langevin (--sampler ula)."""

    SAMPLER: ClassVar[str] = "ula"
    LEVEL_FRACTION: ClassVar[float] = 0.5
    mcmc_steps: int = 10
    """Langevin steps K per MCMC level (0: plain ddpm)."""
    step_scale: float = 4.0
    """Step size c in eta_t = c * beta_t."""
    levels: tuple[int, int] | None = None
    """MCMC levels LO HI, inclusive (default: the less noisy half, 0 to T/2-1)."""
    max_step: float | None = None
    """Upper bound on eta_t (None: no bound)."""
    stable: bool = True
    """Cap eta_t at the curvature bound, a quarter of it on the last levels (docs/samplers.md)."""

    def __post_init__(self):
        check_positive("ula", "mcmc_steps", self.mcmc_steps, integer=True, allow_zero=True)
        check_positive("ula", "step_scale", self.step_scale)
        if self.max_step is not None:
            check_positive("ula", "max_step", self.max_step)


@dataclass(frozen=True)
class UhmcOptions(SamplerOptions):
    """Annealed underdamped HMC without a Metropolis test (--sampler uhmc)."""

    SAMPLER: ClassVar[str] = "uhmc"
    LEVEL_FRACTION: ClassVar[float] = 0.25
    mcmc_steps: int = 2
    """Partially refreshed leapfrog runs K per MCMC level."""
    leapfrog: int = 4
    """Leapfrog steps L per run."""
    step_scale: float = 4.0
    """Step size c: leapfrog step sqrt(2 eta_t), eta_t = c * beta_t capped at the curvature bound."""
    damping: float = 0.9
    """Momentum kept at each refreshment, gamma in [0, 1)."""
    levels: tuple[int, int] | None = None
    """MCMC levels LO HI, inclusive (default: the less noisy quarter, 0 to T/4-1)."""

    def __post_init__(self):
        check_moves("uhmc", self.mcmc_steps, self.leapfrog, self.step_scale, self.damping)


@dataclass(frozen=True)
class SmcOptions(SamplerOptions):
    """Feynman-Kac corrected SMC with MCMC rejuvenation (--sampler smc)."""

    SAMPLER: ClassVar[str] = "smc"
    LEVEL_FRACTION: ClassVar[float] = 0.25
    particles: int = 1
    """Particles per output trajectory (each output is drawn from its own initial state's particles)."""
    ess_threshold: float = 0.5
    """Resample a group when its effective sample size fraction falls below this, in [0, 1]."""
    moves: Literal["ula", "uhmc", "none"] = "uhmc"
    """MCMC moves of the particles at the MCMC levels."""
    move_every: Literal["resample", "level"] = "level"
    """Move at every MCMC level, or only after a resampling."""
    mcmc_steps: int = 2
    """MCMC steps K per MCMC level (U-HMC runs or Langevin steps)."""
    leapfrog: int = 2
    """Leapfrog steps L per U-HMC run."""
    step_scale: float = 4.0
    """Step size c in eta_t = c * beta_t (capped at the curvature bound)."""
    damping: float = 0.5
    """U-HMC momentum kept at each refreshment, in [0, 1)."""
    levels: tuple[int, int] | None = None
    """MCMC levels LO HI, inclusive (default: the less noisy quarter, 0 to T/4-1)."""

    def __post_init__(self):
        check_positive("smc", "particles", self.particles, integer=True)
        if not (isinstance(self.ess_threshold, (int, float)) and 0.0 <= self.ess_threshold <= 1.0):
            raise MotioncompError(f"smc ess_threshold must be in [0, 1], got {self.ess_threshold!r}")
        for name, valid in (("moves", ("ula", "uhmc", "none")), ("move_every", ("resample", "level"))):
            if getattr(self, name) not in valid:
                raise MotioncompError(f"unknown smc {name} '{getattr(self, name)}' (valid: {', '.join(valid)})")
        check_moves("smc", self.mcmc_steps, self.leapfrog, self.step_scale, self.damping)

    def mcmc_levels(self) -> tuple[int, int] | None:
        """(lo, hi) of the levels where the particles move (after :meth:`resolve`), None when they never do."""
        return None if self.moves == "none" else super().mcmc_levels()


@dataclass(frozen=True)
class MalaOptions(SamplerOptions):
    """Annealed Metropolis-adjusted Langevin on energy-parameterised policies (--sampler mala)."""

    SAMPLER: ClassVar[str] = "mala"
    LEVEL_FRACTION: ClassVar[float] = 0.25
    mcmc_steps: int = 4
    """Langevin proposals K per MCMC level."""
    step_scale: float = 16.0
    """Step size c in eta_t = c * beta_t (capped at cap_scale times the curvature bound)."""
    levels: tuple[int, int] | None = None
    """MCMC levels LO HI, inclusive (default: the less noisy quarter, 0 to T/4-1)."""
    cap_scale: float = 2.0
    """Step cap as a multiple of 1 / curvature bound (the acceptance test allows > 1)."""

    def __post_init__(self):
        check_positive("mala", "mcmc_steps", self.mcmc_steps, integer=True, allow_zero=True)
        check_positive("mala", "step_scale", self.step_scale)
        check_positive("mala", "cap_scale", self.cap_scale)


@dataclass(frozen=True)
class HmcOptions(SamplerOptions):
    """Annealed Metropolis-adjusted (generalised) HMC on energy-parameterised policies (--sampler hmc)."""

    SAMPLER: ClassVar[str] = "hmc"
    LEVEL_FRACTION: ClassVar[float] = 0.25
    mcmc_steps: int = 4
    """Partially refreshed, Metropolis-tested leapfrog runs K per MCMC level."""
    leapfrog: int = 2
    """Leapfrog steps L per run."""
    step_scale: float = 16.0
    """Step size c: leapfrog step sqrt(2 eta_t), eta_t = c * beta_t capped at cap_scale / curvature bound."""
    damping: float = 0.9
    """Momentum kept at each refreshment, gamma in [0, 1)."""
    levels: tuple[int, int] | None = None
    """MCMC levels LO HI, inclusive (default: the less noisy quarter, 0 to T/4-1)."""
    cap_scale: float = 2.0
    """Step cap as a multiple of 1 / curvature bound (the acceptance test allows > 1)."""

    def __post_init__(self):
        check_moves("hmc", self.mcmc_steps, self.leapfrog, self.step_scale, self.damping)
        check_positive("hmc", "cap_scale", self.cap_scale)
