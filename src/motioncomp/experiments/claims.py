"""Claims judged from the numbers: every ``holds`` is computed here, never written by hand.

A claim is ``{"claim": str, "holds": True | False | None, "evidence": str}``; ``None`` means the
numbers cannot decide it (e.g. two bootstrap intervals overlap).
"""

from __future__ import annotations

import math

from motioncomp.experiments.report import format_cell


def claim(text: str, holds: bool | None, evidence: str) -> dict:
    """One entry of an experiment's ``claims`` list."""
    return {"claim": text, "holds": None if holds is None else bool(holds), "evidence": evidence}


def show(m: dict | float | None) -> str:
    """An MMD dict as 'value [low, high] (protocol)', a float to 4 significant digits."""
    if isinstance(m, dict) and "value" in m:
        s = format_cell({k: m[k] for k in ("value", "low", "high")})
        return s + (f" ({m['protocol']})" if "protocol" in m else "")
    return format_cell(m)


def ci_less(a: dict, b: dict) -> bool | None:
    """Whether MMD ``a`` < ``b``: True if a's interval lies below b's, False if above, None if they overlap."""
    if a["high"] < b["low"]:
        return True
    if a["low"] > b["high"]:
        return False
    return None


def ci_overlap(a: dict, b: dict) -> bool:
    """Whether the two bootstrap intervals overlap."""
    return not (a["high"] < b["low"] or a["low"] > b["high"])


def finite(*values: float) -> bool:
    """All values are finite numbers (a claim on NaN numbers is inconclusive)."""
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def cm(metres: float) -> str:
    """Metres as centimetres with one decimal."""
    return f"{100 * metres:.1f} cm" if finite(metres) else "nan"


def pct(fraction: float) -> str:
    """A fraction as a whole percentage."""
    return f"{100 * fraction:.0f}%" if finite(fraction) else "nan"
