"""The explorer's status line: what a result's samples are (count, time, digest), how executable they are, how
many clear the obstacles and how many end on the goal; and the line of a refused request."""

from __future__ import annotations

import numpy as np

from motioncomp.explore.checks import GOAL_TOLERANCE_M, on_task


def _num(x: float | None) -> str:
    return "–" if x is None or x != x else f"{x:.3g}"


def constraint_line(result) -> str:
    """"clear of the obstacles: k/n · smallest clearance ..." and "on task k/n ..." of a result (empty when it has
    neither obstacles nor a goal)."""
    parts, n = [], len(result.composed)
    if result.clearance is not None:
        parts.append(f"clear of the obstacles: {int((result.clearance > 0).sum())}/{n} · smallest clearance "
                     f"{100 * float(result.clearance.min()):.1f} cm")
    if result.goal_error is not None:
        parts.append(f"on task {on_task(result.goal_error)}/{n} (ending within {100 * GOAL_TOLERANCE_M:g} cm of "
                     f"the goal; median {1000 * float(np.median(result.goal_error)):.1f} mm)")
    return " · ".join(parts)


def status_text(result) -> str:
    """The status line (markdown) of a :class:`~motioncomp.explore.engine.Result`."""
    x, req = result.executability, result.request
    extra = constraint_line(result)
    return (f"**{req.n} samples** in {result.seconds:.2f} s · paths digest: `{result.digest}`  \n"
            f"inside the FR3's joint limits: {x['inside_limits']}/{x['n']} · jerk ×{_num(x['jerk_ratio'])} "
            f"the policies' alone · time-optimal duration of sample 0: {_num(x['duration_s'])} s "
            f"(policies alone: {', '.join(_num(d) for d in x['parent_durations_s'])} s)"
            + (f"  \n{extra}" if extra else ""))


def refused_text(error: str, result) -> str:
    """The status line when a request failed with the one-line ``error``: the error, then what is still shown."""
    if result is None:
        return f"**error:** {error}"
    return f"**error:** {error} (showing the previous samples)  \n{status_text(result)}"
