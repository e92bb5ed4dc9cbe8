"""Claims judged from the numbers: every ``holds`` is computed here, never written by hand.

A claim is ``{"claim": str, "holds": True | False | None, "evidence": str}``; ``None`` means the
numbers cannot decide it (e.g. two bootstrap intervals overlap). For the report's scoreboard it
also carries ``short`` (the claim in a few words), ``paper`` (the paper's number or finding; None
where the paper has none, e.g. our own checks) and ``ours`` (our number with its interval: an
interval dict ``{"value", "low", "high"}`` or text).
"""

from __future__ import annotations


def claim(text: str, holds: bool | None, evidence: str, *, short: str | None = None,
          paper: str | float | None = None, ours: str | dict | float | None = None, timed: bool = False) -> dict:
    """One entry of an experiment's ``claims`` list (``short`` defaults to ``text``); ``timed``: it is judged on
    wall-clock seconds, so it depends on the machine and its load (marked ``"timed": true``)."""
    out = {"claim": text, "holds": None if holds is None else bool(holds), "evidence": evidence,
           "short": short or text, "paper": paper, "ours": ours}
    return {**out, "timed": True} if timed else out


def fraction_interval(fraction: float, n: int) -> dict:
    """A fraction of ``n`` samples with its 95% Wilson interval, as ``{"value", "low", "high", "n"}``."""
    from scipy.stats import binomtest

    k = int(round(fraction * n))
    ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
    return {"value": float(fraction), "low": float(ci.low), "high": float(ci.high), "n": int(n)}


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


def threshold(value: float, yes: float, no: float) -> bool | None:
    """True if ``value >= yes``, False if ``value <= no``, None (inconclusive) in between."""
    return True if value >= yes else (False if value <= no else None)
