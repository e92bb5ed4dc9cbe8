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


def pct_interval(d: dict) -> str:
    """A fraction interval (:func:`motioncomp.study.claims.fraction_interval`) as '88% [53–98%] of 8'."""
    return f"{pct(d['value'])} [{100 * d['low']:.0f}–{pct(d['high'])}] of {d['n']}"


def interval(m: dict) -> str:
    """An MMD interval as 'value [low, high]' to 3 significant digits (without its protocol), for the scoreboard."""
    v, lo, hi = (f"{m[k]:.3g}" if finite(m[k]) else "nan" for k in ("value", "low", "high"))
    return f"{v} [{lo}, {hi}]"


def mmd_pair(a: dict, b: dict) -> str:
    """Two MMD intervals as 'a [lo, hi] vs b [lo, hi]'."""
    return f"{interval(a)} vs {interval(b)}"


def ours_cell(v) -> str:
    """A scoreboard's 'ours' cell: fraction intervals as percentages, MMD intervals as 'v [lo, hi]', text as is."""
    if isinstance(v, dict) and "n" in v and {"value", "low", "high"} <= v.keys():
        return pct_interval(v)
    if isinstance(v, dict) and {"value", "low", "high"} <= v.keys():
        return interval(v)
    return format_cell(v)
