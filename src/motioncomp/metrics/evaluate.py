"""Compare two trajectory sets: MMD-FK at the paper's and a sharp gamma (optionally with bootstrap CIs),
ee-only and config-space MMD, and the smoothness summary of both sets with their ratios."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from motioncomp.metrics.bootstrap import bootstrap_from_grams
from motioncomp.metrics.mmd import (DEFAULT_GAMMA, SHARP_GAMMA, check_joint_pair, comparison_protocol, grams,
                                    mmd_config, mmd_fk_points, mmd_from_grams, points_to_features,
                                    select_control_points, shared_initial_fraction)
from motioncomp.metrics.summary import format_smoothness, smoothness_summary
from motioncomp.robot.kinematics import default_fk
from motioncomp.runtime.files import atomic_write_json
from motioncomp.trajectories import TrajectorySet, load_trajectories


def _ci(K: tuple, bootstrap: int, seed: int, level: float) -> dict | None:
    if not bootstrap:
        return None
    boot = bootstrap_from_grams(*K, n_boot=bootstrap, seed=seed, level=level)
    return dict(low=boot["low"], high=boot["high"], level=boot["level"], n_boot=boot["n_boot"], seed=seed)


def evaluate_sets(
    a: TrajectorySet | Path | str,
    b: TrajectorySet | Path | str,
    gamma: float = DEFAULT_GAMMA,
    bootstrap: int = 0,
    seed: int = 0,
    level: float = 0.95,
    control_points: Sequence[str] | None = None,
    sharp_gamma: float = SHARP_GAMMA,
    duration_paths: int | None = 20,
) -> dict:
    """MMD-FK between two trajectory sets (objects, dataset dirs or ``.npz`` files), as a JSON-ready dict.

    Keys: ``value`` (MMD-FK^2), ``gamma``, ``control_points`` (names), ``m``, ``n``, ``states``
    (L+1), ``protocol`` (``"paired"`` when both sets start from the same multiset of initial
    states, which biases the value low; ``"partly paired"`` when only some are shared; else
    ``"independent"``), ``shared_q0_fraction``,
    ``mmd_ee``, ``mmd_config`` and ``ci`` (``None``, or ``{low, high, level, n_boot, seed}`` from
    ``bootstrap`` replicates), ``sharp`` (``{value, gamma, ci}``: MMD-FK at ``sharp_gamma``, which
    resolves centimetre differences between nearby paths) and ``smoothness``
    (:func:`motioncomp.metrics.summary.smoothness_summary` of a against b as the reference, the
    first ``duration_paths`` of each timed, all when None, none when 0; None for under 4 states).
    """
    sets = [s if isinstance(s, TrajectorySet) else load_trajectories(Path(s)) for s in (a, b)]
    X, Y = check_joint_pair(sets[0].q, sets[1].q, None)
    fk = default_fk()
    idx = select_control_points(fk.control_point_names, control_points)
    PX, PY = fk.points(X), fk.points(Y)  # FK once; ee-only reuses the last point
    FX, FY = points_to_features(PX[..., idx, :]), points_to_features(PY[..., idx, :])
    K = grams(FX, FY, gamma)
    K_sharp = grams(FX, FY, sharp_gamma)
    result = dict(
        value=mmd_from_grams(*K),
        gamma=float(gamma),
        control_points=[fk.control_point_names[i] for i in idx],
        m=len(X),
        n=len(Y),
        states=int(X.shape[1]),
        protocol=comparison_protocol(X, Y),
        shared_q0_fraction=shared_initial_fraction(X, Y),
        mmd_ee=mmd_fk_points(PX[..., -1:, :], PY[..., -1:, :], gamma),
        mmd_config=mmd_config(X, Y, gamma),
        ci=_ci(K, bootstrap, seed, level),
        sharp=dict(value=mmd_from_grams(*K_sharp), gamma=float(sharp_gamma),
                   ci=_ci(K_sharp, bootstrap, seed, level)),
        smoothness=(smoothness_summary(sets[0], sets[1], max_duration_paths=duration_paths)
                    if X.shape[1] >= 4 else None),
    )
    for key, s in zip(("a", "b"), (a, b)):
        if not isinstance(s, TrajectorySet):
            result[key] = str(s)
    return result


def format_evaluation(result: dict) -> str:
    """Human-readable lines for :func:`evaluate_sets`' result."""
    lines = [f"MMD-FK   {result['value']:.6f}" + _ci_text(result.get("ci"))]
    if result.get("sharp"):
        sharp = result["sharp"]
        lines.append(f"MMD-FK   {sharp['value']:.6f} at gamma={sharp['gamma']:g} (sharp)" + _ci_text(sharp["ci"]))
    lines += [
        f"MMD-ee   {result['mmd_ee']:.6f}",
        f"MMD-q    {result['mmd_config']:.6f}",
        f"protocol {result['protocol']} (shared q0 fraction {result['shared_q0_fraction']:.2f}), "
        f"m={result['m']} n={result['n']} states={result['states']} gamma={result['gamma']:g}",
        f"control points: {', '.join(result['control_points'])}",
    ]
    if result.get("smoothness"):
        lines += format_smoothness(result["smoothness"])
    return "\n".join(lines)


def _ci_text(ci: dict | None) -> str:
    if not ci:
        return ""
    return (f"   {100 * ci['level']:.0f}% CI [{ci['low']:.6f}, {ci['high']:.6f}] "
            f"({ci['n_boot']} bootstrap replicates)")


def write_evaluation(path: Path, result: dict) -> None:
    """Write the result as JSON atomically."""
    atomic_write_json(Path(path), result)
