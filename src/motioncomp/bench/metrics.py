"""Benchmarks of forward kinematics and MMD-FK (targets: FK >= 200k configurations/s on one core,
MMD-FK of 1000 x 1000 trajectories < 2 s, 200 bootstrap replicates of 250 x 250 fast).

The FK runs on one core by construction (NumPy element-wise work and 3x3 products, which BLAS
does not thread); ``cpu_per_wall`` reports the measured CPU seconds per wall second to show it
(below 1 when other processes share the core; ``points_configs_per_cpu_s`` then still gives the
one-core rate).
The MMD's Gram products use BLAS and may use several threads.
"""

from __future__ import annotations

import time

import numpy as np

from motioncomp.bench.common import median_time


def random_joint_paths(rng: np.random.Generator, n: int, states: int = 65, shift: float = 0.0) -> np.ndarray:
    """Synthetic smooth joint trajectories (n, states, 7) within the FR3's limits.

    Each starts near the home pose and moves along a random joint direction with a
    minimum-jerk profile; ``shift`` (rad) is added to every joint at every state.
    """
    from motioncomp.robot.fr3 import home_qpos, joint_limits

    lo, hi = joint_limits()
    s = np.linspace(0.0, 1.0, states)
    profile = 10 * s**3 - 15 * s**4 + 6 * s**5
    q0 = home_qpos() + rng.normal(0.0, 0.15, (n, 7))
    motion = rng.normal(0.0, 0.3, (n, 7))
    q = q0[:, None] + profile[None, :, None] * motion[:, None] + shift
    return np.clip(q, lo + 0.05, hi - 0.05)


def _cpu_and_wall(fn) -> tuple[float, float]:
    c0, w0 = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c0, time.perf_counter() - w0


def bench_fk(n: int = 100_000, repeats: int = 7, seed: int = 0) -> dict:
    """Configurations per second of ``default_fk().points`` (and ``.ee``) on ``n`` random configurations."""
    from motioncomp.robot.fr3 import joint_limits
    from motioncomp.robot.kinematics import default_fk

    fk = default_fk()
    lo, hi = joint_limits()
    q = np.random.default_rng(seed).uniform(lo, hi, (n, 7))
    pts = median_time(lambda: fk.points(q), repeats=repeats, warmup=1)
    ee = median_time(lambda: fk.ee(q), repeats=repeats, warmup=1)
    cpu, wall = _cpu_and_wall(lambda: fk.points(q))
    return {
        "n": n,
        "points_configs_per_s": n / pts["median_s"],
        "ee_configs_per_s": n / ee["median_s"],
        "points_median_s": pts["median_s"],
        "ee_median_s": ee["median_s"],
        "points_configs_per_cpu_s": n / cpu,  # robust to other processes sharing the core
        "cpu_per_wall": cpu / wall,
        "target_configs_per_s": 200_000,
        "repeats": repeats,
    }


def bench_mmd(m: int = 1000, n: int = 1000, states: int = 65, repeats: int = 3, seed: int = 0) -> dict:
    """Seconds for ``mmd_fk`` (FK included) on m x n synthetic trajectories, and for the Gram part alone."""
    from motioncomp.metrics.mmd import fk_points, mmd_fk, mmd_fk_points

    rng = np.random.default_rng(seed)
    X, Y = random_joint_paths(rng, m, states), random_joint_paths(rng, n, states, shift=0.05)
    full = median_time(lambda: mmd_fk(X, Y), repeats=repeats, warmup=1)
    PX, PY = fk_points(X), fk_points(Y)
    gram = median_time(lambda: mmd_fk_points(PX, PY), repeats=repeats, warmup=1)
    return {
        "m": m, "n": n, "states": states,
        "mmd_fk_median_s": full["median_s"],
        "gram_only_median_s": gram["median_s"],
        "value": mmd_fk(X, Y),
        "target_s": 2.0,
        "repeats": repeats,
    }


def bench_bootstrap(m: int = 250, n: int = 250, n_boot: int = 200, states: int = 65, repeats: int = 3) -> dict:
    """Seconds for ``mmd_bootstrap`` with ``n_boot`` replicates on m x n synthetic trajectories."""
    from motioncomp.metrics.bootstrap import mmd_bootstrap

    rng = np.random.default_rng(1)
    X, Y = random_joint_paths(rng, m, states), random_joint_paths(rng, n, states)
    t = median_time(lambda: mmd_bootstrap(X, Y, n_boot=n_boot), repeats=repeats, warmup=1)
    r = mmd_bootstrap(X, Y, n_boot=n_boot)
    return {"m": m, "n": n, "n_boot": n_boot, "median_s": t["median_s"], "value": r["value"],
            "low": r["low"], "high": r["high"], "repeats": repeats}


def bench_gamma(a, b, c=None, gammas: tuple[float, ...] = (0.1, 0.3, 1.0, 3.0, 10.0)) -> dict:
    """How gamma shapes MMD-FK on real sets: ``a`` and ``b`` two independent draws of one motion,
    ``c`` (optional) a different motion. Reports per-control-point median squared path distances
    within ``a`` and between ``a`` and ``c``, and the noise floor MMD(a, b) vs the signal MMD(a, c)
    for each gamma. Arguments are trajectory sets or paths.
    """
    from pathlib import Path

    from motioncomp.metrics.mmd import fk_points, mmd_fk_points, points_to_features, sq_distances
    from motioncomp.trajectories import TrajectorySet, load_trajectories

    load = lambda s: s.q if isinstance(s, TrajectorySet) else load_trajectories(Path(s)).q  # noqa: E731
    P = {k: fk_points(load(s)) for k, s in (("a", a), ("b", b), ("c", c)) if s is not None}

    def median_d2(PA, PB):
        FA, FB = points_to_features(PA), points_to_features(PB)
        return [float(np.median(sq_distances(FA[:, m], FB[:, m]))) for m in range(FA.shape[1])]

    out = {"median_d2_within_a": median_d2(P["a"][:200], P["a"][200:400] if len(P["a"]) >= 400 else P["a"])}
    if "c" in P:
        out["median_d2_a_vs_c"] = median_d2(P["a"][:200], P["c"][:200])
    out["floor"] = {g: mmd_fk_points(P["a"], P["b"], g) for g in gammas}
    if "c" in P:
        out["signal"] = {g: mmd_fk_points(P["a"], P["c"], g) for g in gammas}
        out["signal_over_floor"] = {g: out["signal"][g] / abs(out["floor"][g]) for g in gammas}
    return out
