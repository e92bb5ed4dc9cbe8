"""How the study prints numbers: table cells, MMD intervals, centimetres and percentages."""

from __future__ import annotations

import math


def format_cell(v) -> str:
    """A table cell: floats to 4 significant digits, CI triples as 'v [lo, hi]'."""
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return f"{v:.4g}"
    if isinstance(v, dict) and {"value", "low", "high"} <= v.keys():
        return f"{format_cell(v['value'])} [{format_cell(v['low'])}, {format_cell(v['high'])}]"
    return str(v)


def show(m: dict | float | None) -> str:
    """An MMD dict as 'value [low, high] (protocol)', a float to 4 significant digits."""
    if isinstance(m, dict) and "value" in m:
        s = format_cell({k: m[k] for k in ("value", "low", "high")})
        return s + (f" ({m['protocol']})" if "protocol" in m else "")
    return format_cell(m)


def finite(*values: float) -> bool:
    """All values are finite numbers (a claim on NaN numbers is inconclusive)."""
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def cm(metres: float) -> str:
    """Metres as centimetres with one decimal."""
    return f"{100 * metres:.1f} cm" if finite(metres) else "nan"


def pct(fraction: float) -> str:
    """A fraction as a whole percentage."""
    return f"{100 * fraction:.0f}%" if finite(fraction) else "nan"
