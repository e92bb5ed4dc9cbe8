"""One JSON-ready smoothness and executability summary of a trajectory set, optionally against a reference.

:func:`smoothness_summary` gathers the per-trajectory measures of :mod:`motioncomp.metrics.smoothness`
and :mod:`motioncomp.metrics.endpoint` into set statistics, the numbers ``evaluate`` prints and the
study tabulates. Units are SI: jerk in rad per step³, durations in s, distances in m, angles in rad.

Ratios are samples over reference:

* ``jerk_ratio``: ratio of the set MEANS of per-trajectory jerk. A few chattering samples are
  exactly what a sampler must not produce, and a mean counts them where a median hides them.
* ``duration_ratio``: ratio of the MEDIANS of the time-optimal durations (the first
  ``max_duration_paths`` paths of each set, default 20; all when None). One stuck path would
  dominate a mean; the median is the typical time a user waits for one motion.
"""

from __future__ import annotations

import numpy as np

from motioncomp.metrics.endpoint import reach_endpoint_error
from motioncomp.metrics.smoothness import (joint_limit_violations, joint_paths, time_optimal_durations, trajectory_jerk,
                                           trajectory_peak_jerk)
from motioncomp.robot.limits import JointLimits, fr3_limits
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet

JERK_UNIT = "rad/step^3"


def _num(x) -> float | None:
    """A finite float, or None (JSON has no NaN)."""
    x = float(x)
    return x if np.isfinite(x) else None


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or b <= 0 else a / b


def _durations(q: np.ndarray, limits: JointLimits, max_paths: int | None, known: np.ndarray | None) -> dict:
    if max_paths is not None and max_paths < 0:
        raise MotioncompError(f"the number of paths to time must be >= 0, got {max_paths}")
    if max_paths == 0:
        return dict(duration_median=None, duration_mean=None, duration_paths=0, duration_failed=0)
    if known is None:
        d = time_optimal_durations(q, limits, max_paths)
    else:
        d = np.asarray(known, dtype=np.float64)[:max_paths]
    ok = d[np.isfinite(d)]
    return dict(duration_median=_num(np.median(ok)) if ok.size else None,
                duration_mean=_num(ok.mean()) if ok.size else None,
                duration_paths=int(d.size), duration_failed=int(d.size - ok.size))


def _endpoint(ts: TrajectorySet, spec: str | None) -> dict | None:
    ee = ts.ee
    if ee is None and spec is not None:
        from motioncomp.robot.kinematics import default_fk

        ee = default_fk().ee(ts.q)
    err = reach_endpoint_error(ee, spec) if ee is not None else None
    if err is None:
        return None
    off, along = err["off_axis"], err["along"]
    return dict(spec=spec, off_axis_median=_num(np.median(off)), off_axis_p95=_num(np.quantile(off, 0.95)),
                off_axis_max=_num(off.max()), along_median=_num(np.median(along)))


def set_summary(ts: TrajectorySet, limits: JointLimits | None = None, max_duration_paths: int | None = 20,
                spec: str | None = None, durations: np.ndarray | None = None) -> dict:
    """Smoothness, duration, joint-limit and (for a reach ``spec``) end-point statistics of one set.

    Keys: ``n``, ``dt`` (from meta, None if absent), ``jerk_mean``, ``jerk_median``,
    ``peak_jerk_median`` (median over trajectories of each one's peak), ``peak_jerk_max``,
    ``duration_median``, ``duration_mean``, ``duration_paths`` (how many were timed: the first
    ``max_duration_paths``, all when None, none when 0), ``duration_failed`` (paths toppra could
    not time), ``limits`` (:func:`joint_limit_violations`) and ``endpoint`` (None, or
    ``{spec, off_axis_median, off_axis_p95, off_axis_max, along_median}``). ``durations``, when
    given, are the paths' durations already computed (NaN where toppra failed), in place of the solves.
    """
    limits = fr3_limits() if limits is None else limits
    q = joint_paths(ts.q, dof=limits.dof, min_states=4)
    jerk, peak = trajectory_jerk(q), trajectory_peak_jerk(q)
    dt = ts.meta.get("dt")
    return dict(
        n=int(len(q)), dt=None if dt is None else float(dt),
        jerk_mean=float(jerk.mean()), jerk_median=float(np.median(jerk)),
        peak_jerk_median=float(np.median(peak)), peak_jerk_max=float(peak.max()),
        **_durations(q, limits, max_duration_paths, durations),
        limits=joint_limit_violations(q, limits),
        endpoint=_endpoint(ts, spec),
    )


def smoothness_summary(samples: TrajectorySet, reference: TrajectorySet | None = None, *,
                       max_duration_paths: int | None = 20, limits: JointLimits | None = None,
                       spec: str | None = None,
                       durations: tuple[np.ndarray | None, np.ndarray | None] = (None, None)) -> dict:
    """Summaries of ``samples`` and ``reference`` (see :func:`set_summary`) and the ratios samples / reference.

    Returns ``dict(jerk_unit, samples, reference, jerk_ratio, duration_ratio, ratios)``;
    ``reference`` and the ratios are None without a reference set (or when the reference's value
    is 0 or missing). The end-point spec of each set is ``spec`` when given, else the set's own
    ``meta["spec"]``, else the other set's. ``durations``: each set's precomputed durations, or None
    to time it here. Deterministic: no randomness is involved.
    """
    specs = [s.meta.get("spec") if s is not None else None for s in (samples, reference)]
    own = [spec or specs[0] or specs[1], spec or specs[1] or specs[0]]
    a = set_summary(samples, limits, max_duration_paths, own[0], durations[0])
    b = None if reference is None else set_summary(reference, limits, max_duration_paths, own[1], durations[1])
    return dict(
        jerk_unit=JERK_UNIT, samples=a, reference=b,
        jerk_ratio=None if b is None else _ratio(a["jerk_mean"], b["jerk_mean"]),
        duration_ratio=None if b is None else _ratio(a["duration_median"], b["duration_median"]),
        ratios="jerk: ratio of set means; duration: ratio of medians (samples / reference)",
    )


def format_smoothness(summary: dict, names: tuple[str, str] = ("A", "B")) -> list[str]:
    """Human-readable lines for :func:`smoothness_summary`: jerk in mrad/step³, durations in s, errors in mm."""
    lines = []
    for name, s in zip(names, (summary["samples"], summary["reference"])):
        if s is None:
            continue
        dur = "–" if s["duration_median"] is None else f"{s['duration_median']:.3f} s"
        lim = s["limits"]
        line = (f"{name}: jerk mean {1e3 * s['jerk_mean']:.4f} median {1e3 * s['jerk_median']:.4f} "
                f"peak median {1e3 * s['peak_jerk_median']:.3f} max {1e3 * s['peak_jerk_max']:.3f} mrad/step^3; "
                f"duration median {dur} ({s['duration_paths']} timed, {s['duration_failed']} failed); "
                f"outside joint limits {lim['outside']}/{s['n']} (worst {lim['worst_rad']:.4f} rad)")
        lines.append(line)
        ep = s["endpoint"]
        if ep is not None:
            lines.append(f"{name}: {ep['spec']} end point off-axis median {1e3 * ep['off_axis_median']:.2f} "
                         f"p95 {1e3 * ep['off_axis_p95']:.2f} max {1e3 * ep['off_axis_max']:.2f} mm, "
                         f"along-axis median {1e3 * ep['along_median']:.1f} mm")
    fmt = lambda r: "–" if r is None else f"{r:.3g}"  # noqa: E731
    if summary["reference"] is not None:
        lines.append(f"{names[0]}/{names[1]}: jerk ratio {fmt(summary['jerk_ratio'])} (means), "
                     f"duration ratio {fmt(summary['duration_ratio'])} (medians)")
    return lines
