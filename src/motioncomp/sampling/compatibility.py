"""Can these denoisers be composed? One-line errors that name the field that differs and both values."""

from __future__ import annotations

import json
from typing import Any, Sequence

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.denoiser import denoiser_info

# Compared first and in this order; any other signature key is compared after them.
SIGNATURE_FIELDS = ("horizon", "dof", "robot", "schedule", "representation")


def _show(v: Any) -> str:
    return json.dumps(v, sort_keys=True, default=str) if isinstance(v, (dict, list, tuple)) else repr(v)


def first_difference(a: Any, b: Any, path: str = "") -> tuple[str, Any, Any] | None:
    """The first (dotted path, value a, value b) where ``a`` and ``b`` differ, descending into dicts; else None."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in list(a) + [k for k in b if k not in a]:
            sub = f"{path}.{key}" if path else str(key)
            if key not in a or key not in b:
                return sub, a.get(key, "<missing>"), b.get(key, "<missing>")
            found = first_difference(a[key], b[key], sub)
            if found:
                return found
        return None
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        a, b = list(a), list(b)
    return None if a == b else (path, a, b)


def _label(names: Sequence[str] | None, i: int) -> str:
    return names[i] if names else f"denoiser {i + 1}"


def check_compatible(denoisers: Sequence, names: Sequence[str] | None = None) -> None:
    """Raise a one-line :class:`MotioncompError` unless every denoiser matches the first one.

    Compared: the schedule, the event shape (when both have one), the clip range, and every
    signature field (horizon, dof, robot, schedule, representation, then any other key) where
    both have a signature. ``names`` (e.g. run directories) label the denoisers in the message.
    """
    if not denoisers:
        raise MotioncompError("nothing to compose: give at least one denoiser")
    ref = denoiser_info(denoisers[0])
    for i, den in enumerate(denoisers[1:], start=1):
        where = f"cannot compose {_label(names, 0)} with {_label(names, i)}"
        for attr in ("schedule", "eps"):
            if not hasattr(den, attr):
                raise MotioncompError(f"{where}: {_label(names, i)} is not a denoiser (no '{attr}')")
        d = denoiser_info(den)
        sa, sb = ref.signature, d.signature
        if sa is not None and sb is not None:
            keys = [k for k in SIGNATURE_FIELDS if k in sa or k in sb]
            keys += [k for k in list(sa) + list(sb) if k not in keys and k not in SIGNATURE_FIELDS]
            for key in dict.fromkeys(keys):
                found = first_difference(sa.get(key, "<missing>"), sb.get(key, "<missing>"), key)
                if found:
                    field, va, vb = found
                    raise MotioncompError(f"{where}: {field} differs ({_show(va)} vs {_show(vb)})")
        if ref.schedule != d.schedule:
            found = first_difference(ref.schedule.config.to_dict(), d.schedule.config.to_dict(), "schedule")
            field, va, vb = found or ("schedule", ref.schedule, d.schedule)
            raise MotioncompError(f"{where}: {field} differs ({_show(va)} vs {_show(vb)})")
        ea, eb = ref.event_shape, d.event_shape
        if ea is not None and eb is not None and tuple(ea) != tuple(eb):
            raise MotioncompError(f"{where}: event_shape differs ({tuple(ea)} vs {tuple(eb)})")
        ca, cb = ref.clip_range, d.clip_range
        if ca != cb:
            raise MotioncompError(f"{where}: clip_range differs ({ca} vs {cb})")
