"""Compare two trajectory sets: MMD-FK (optionally with a bootstrap CI), ee-only and config-space MMD."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from motioncomp.io import TrajectorySet, atomic_write_json, load_trajectories
from motioncomp.metrics.bootstrap import bootstrap_from_grams
from motioncomp.metrics.mmd import (
    DEFAULT_GAMMA,
    check_joint_pair,
    comparison_protocol,
    grams,
    mmd_config,
    mmd_from_grams,
    mmd_fk_points,
    points_to_features,
    select_control_points,
    shared_initial_fraction,
)
from motioncomp.robot.kinematics import default_fk


def evaluate_sets(
    a: TrajectorySet | Path | str,
    b: TrajectorySet | Path | str,
    gamma: float = DEFAULT_GAMMA,
    bootstrap: int = 0,
    seed: int = 0,
    level: float = 0.95,
    control_points: Sequence[str] | None = None,
) -> dict:
    """MMD-FK between two trajectory sets (objects, dataset dirs or ``.npz`` files), as a JSON-ready dict.

    Keys: ``value`` (MMD-FK^2), ``gamma``, ``control_points`` (names), ``m``, ``n``, ``states``
    (L+1), ``protocol`` (``"paired"`` when both sets start from the same multiset of initial
    states, which biases the value low; ``"partly paired"`` when only some are shared; else
    ``"independent"``), ``shared_q0_fraction``,
    ``mmd_ee``, ``mmd_config`` and ``ci`` (``None``, or ``{low, high, level, n_boot, seed}`` from
    ``bootstrap`` replicates).
    """
    sets = [s if isinstance(s, TrajectorySet) else load_trajectories(Path(s)) for s in (a, b)]
    X, Y = check_joint_pair(sets[0].q, sets[1].q, None)
    fk = default_fk()
    idx = select_control_points(fk.control_point_names, control_points)
    PX, PY = fk.points(X), fk.points(Y)  # FK once; ee-only reuses the last point
    FX, FY = points_to_features(PX[..., idx, :]), points_to_features(PY[..., idx, :])
    Kxx, Kyy, Kxy = grams(FX, FY, gamma)
    result = dict(
        value=mmd_from_grams(Kxx, Kyy, Kxy),
        gamma=float(gamma),
        control_points=[fk.control_point_names[i] for i in idx],
        m=len(X),
        n=len(Y),
        states=int(X.shape[1]),
        protocol=comparison_protocol(X, Y),
        shared_q0_fraction=shared_initial_fraction(X, Y),
        mmd_ee=mmd_fk_points(PX[..., -1:, :], PY[..., -1:, :], gamma),
        mmd_config=mmd_config(X, Y, gamma),
        ci=None,
    )
    if bootstrap:
        boot = bootstrap_from_grams(Kxx, Kyy, Kxy, n_boot=bootstrap, seed=seed, level=level)
        result["ci"] = dict(low=boot["low"], high=boot["high"], level=boot["level"], n_boot=boot["n_boot"], seed=seed)
    for key, s in zip(("a", "b"), (a, b)):
        if not isinstance(s, TrajectorySet):
            result[key] = str(s)
    return result


def format_evaluation(result: dict) -> str:
    """Human-readable lines for :func:`evaluate_sets`' result."""
    lines = [f"MMD-FK   {result['value']:.6f}"]
    if result.get("ci"):
        ci = result["ci"]
        lines[0] += f"   {100 * ci['level']:.0f}% CI [{ci['low']:.6f}, {ci['high']:.6f}] ({ci['n_boot']} bootstrap replicates)"
    lines += [
        f"MMD-ee   {result['mmd_ee']:.6f}",
        f"MMD-q    {result['mmd_config']:.6f}",
        f"protocol {result['protocol']} (shared q0 fraction {result['shared_q0_fraction']:.2f}), "
        f"m={result['m']} n={result['n']} states={result['states']} gamma={result['gamma']:g}",
        f"control points: {', '.join(result['control_points'])}",
    ]
    return "\n".join(lines)


def write_evaluation(path: Path, result: dict) -> None:
    """Write the result as JSON atomically."""
    atomic_write_json(Path(path), result)
