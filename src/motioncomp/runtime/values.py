"""Checks of single argument values that every layer runs before doing work: seeds, counts, finite numbers.

Seeds are integers in [0, 2**32 - 1] everywhere (what ``numpy.random.SeedSequence`` and
``torch.Generator`` both take without remapping). This module imports nothing heavy, so bad
arguments fail before torch loads.
"""

from __future__ import annotations

import math
import sys

from motioncomp.runtime.errors import MotioncompError

SEED_MAX = 2**32 - 1


def check_seed(seed: int, flag: str = "--seed") -> int:
    """``seed`` if it is an integer in [0, 2**32 - 1], else a one-line error naming ``flag``."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX:
        raise MotioncompError(f"{flag} must be an integer from 0 to {SEED_MAX}, got {seed}")
    return seed


def check_positive(value, flag: str, allow_none: bool = False, minimum: float = 1) -> None:
    """One-line error unless ``value`` >= ``minimum`` (and finite); ``None`` passes when ``allow_none``."""
    if value is None and allow_none:
        return
    if value is None or not (isinstance(value, (int, float)) and math.isfinite(value) and value >= minimum):
        bound = "> 0" if minimum == 1 else f">= {minimum:g}"
        raise MotioncompError(f"{flag} must be {bound}, got {value}")


def check_finite(value: float, flag: str, positive: bool = False) -> None:
    """One-line error unless ``value`` is a finite number (and, when ``positive``, > 0 and not subnormal:
    a positive value below ``sys.float_info.min`` overflows to inf when inverted)."""
    if not math.isfinite(value) or (positive and not value >= sys.float_info.min):
        raise MotioncompError(f"{flag} must be a finite{' positive (not subnormal)' if positive else ''} number, "
                              f"got {value}")


MAX_THREADS = 1024  # torch takes any int32; far past any machine's cores, and a huge value hangs thread start-up


def check_threads(threads: int | None, flag: str = "--threads") -> None:
    """One-line error unless ``threads`` is None or an integer from 1 to :data:`MAX_THREADS`."""
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or not 1 <= threads <= MAX_THREADS):
        raise MotioncompError(f"{flag} must be an integer from 1 to {MAX_THREADS}, got {threads}")


def warn(message: str) -> None:
    """Print ``motioncomp: warning: message`` on stderr."""
    print(f"motioncomp: warning: {message}", file=sys.stderr)


def parse_numbers(text: str, sep: str, what: str) -> list[float]:
    """``"0.5,0.5"`` -> [0.5, 0.5]; one-line error naming ``what`` otherwise."""
    try:
        return [float(v) for v in text.split(sep)]
    except ValueError:
        raise MotioncompError(f"{what} must be numbers separated by '{sep}', got '{text}'") from None
