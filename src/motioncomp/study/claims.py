"""Claims judged from the numbers: every ``holds`` is computed here, never written by hand.

A claim is ``{"claim": str, "holds": True | False | None, "evidence": str}``; ``None`` means the
numbers cannot decide it (e.g. two bootstrap intervals overlap).
"""

from __future__ import annotations


def claim(text: str, holds: bool | None, evidence: str) -> dict:
    """One entry of an experiment's ``claims`` list."""
    return {"claim": text, "holds": None if holds is None else bool(holds), "evidence": evidence}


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
