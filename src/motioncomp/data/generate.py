"""Demonstration generator: sample a spec, track it with differential IK, reject and resample.

Demonstration ``i`` draws everything (its mixture label, initial state, primitive parameters and
any retries) from its own generator ``default_rng(SeedSequence(seed).spawn(n)[i])``, so the
output depends only on ``seed`` and ``n``, not on the number of worker processes.

A demonstration is rejected, and redrawn with the same label, when its end-effector position
error exceeds ``max_error`` anywhere (reason ``tracking_error``), when it leaves the joint limits
minus the IK margin (``joint_limits``), or when :func:`motioncomp.data.quality.rejection_reason`
finds it unclean: it passes near a singularity (``near_singular``), a joint chatters
(``ik_chatter``) or its jerk exceeds the bound the primitive implies (``jerk_bound``). A draw that
passes all of those but whose tracking entered the IK's singularity-damping band (the smallest
singular value of the site Jacobian below ``IKConfig.singular_threshold`` at any QP solve or the last
state, ``TrackResult.min_sigma``) is redrawn too (``singular_band``): the damping departs from the
primitive's own joint path there, a single-step kink (docs/demo-quality.md), so no accepted
demonstration enters the band; ``meta["singular_band"]`` records the threshold, the count and the
smallest sigma left. With given initial states (``q0``) only the primitive parameters are redrawn.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

import motioncomp
from motioncomp.data.defaults import DEFAULT_DT, DEFAULT_HORIZON
from motioncomp.data.quality import REASONS, rejection_reason
from motioncomp.data.spec import Spec, parse_spec
from motioncomp.robot import workspace
from motioncomp.robot.fr3 import DOF, EE_SITE, MODEL_ENTRY, ROBOT_NAME
from motioncomp.robot.ik import DiffIK, IKConfig
from motioncomp.robot.jacobian import SiteJacobian
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.faults import fault_point
from motioncomp.runtime.resources import check_memory, demonstrations_bytes
from motioncomp.runtime.values import check_finite, check_seed
from motioncomp.runtime.workers import guard_worker, stop_pool
from motioncomp.trajectories import TrajectorySet, load_q0_array, load_trajectories

MAX_ERROR = 5e-3  # m
MAX_ATTEMPTS = 50  # per demonstration


@dataclass
class Demo:
    """One accepted demonstration and the reasons of the draws rejected before it."""

    q: np.ndarray  # (L+1, 7)
    ee: np.ndarray  # (L+1, 3)
    label: int
    params: np.ndarray  # (P,)
    max_error: float  # m
    reasons: tuple[str, ...]  # one entry per rejected draw, in order
    min_sigma: float = float("inf")  # smallest singular value of the site Jacobian the tracking met

    @property
    def rejected(self) -> int:
        """How many draws were rejected before this one."""
        return len(self.reasons)


def make_demo(
    spec: Spec, rng: np.random.Generator, ik: DiffIK, horizon: int, q0: np.ndarray | None = None,
    max_error: float = MAX_ERROR, max_attempts: int = MAX_ATTEMPTS, jac: SiteJacobian | None = None,
) -> Demo:
    """Draw and track one demonstration of ``spec`` (from ``q0`` if given, else a random start).

    ``jac`` evaluates the quality checks (default: a new one on ``ik``'s model)."""
    jac = SiteJacobian(ik.model) if jac is None else jac
    label = spec.sample_label(rng)
    s = np.arange(horizon + 1) / horizon
    reasons: list[str] = []
    for _ in range(max_attempts):
        start = workspace.random_initial_state(rng, ik) if q0 is None else q0
        params = spec.sample_params(label, rng)
        p0, _ = ik.pose(start)
        targets = p0 + spec.displacement(s, label, params)
        res = ik.track(start, targets[1:])
        reason = ("tracking_error" if res.max_error > max_error else "joint_limits" if not res.within_limits
                  else rejection_reason(res.q, targets, jac))
        if reason is None and res.min_sigma < ik.config.singular_threshold:
            reason = "singular_band"
        if reason is None:
            return Demo(res.q, res.ee, label, params, res.max_error, tuple(reasons), res.min_sigma)
        reasons.append(reason)
    where = "the given q0" if q0 is not None else "random initial states"
    counts = ", ".join(f"{r} {reasons.count(r)}" for r in REASONS if r in reasons)
    raise MotioncompError(
        f"could not track '{spec.names[label]}' within {max_error * 1e3:g} mm and the joint limits "
        f"from {where} in {max_attempts} attempts ({counts})"
    )


# -- worker processes: one DiffIK per process --------------------------------------------------
_WORKER: dict = {}


def _init_worker(parent: int, spec_text: str, ik_config: IKConfig, horizon: int, max_error: float,
                 max_attempts: int) -> None:
    guard_worker(parent)  # die with the parent; Ctrl-C is the parent's to handle
    ik = DiffIK(ik_config)
    _WORKER.update(spec=parse_spec(spec_text), ik=ik, jac=SiteJacobian(ik.model), horizon=horizon,
                   max_error=max_error, max_attempts=max_attempts)


def _work(job: tuple[np.random.SeedSequence, np.ndarray | None]) -> Demo:
    seq, q0 = job
    w = _WORKER
    return make_demo(w["spec"], np.random.default_rng(seq), w["ik"], w["horizon"], q0, w["max_error"],
                     w["max_attempts"], w["jac"])


def _start_method() -> str:
    # fork reuses the parsed MjModel (loading the FR3 meshes takes seconds); spawn elsewhere
    return "fork" if sys.platform == "linux" else "spawn"


def _check_q0(q0: np.ndarray, ik: DiffIK) -> np.ndarray:
    q0 = np.asarray(q0, dtype=np.float64)
    if q0.ndim != 2 or q0.shape[1] != DOF or len(q0) == 0:
        raise MotioncompError(f"q0 must have shape (n, {DOF}) with n >= 1, got {q0.shape}")
    if not np.isfinite(q0).all():
        raise MotioncompError("q0 contains NaN or inf")
    bad = [i for i, q in enumerate(q0) if not ik.within_limits(q)]
    if bad:
        raise MotioncompError(
            f"q0 rows {bad[:5]}{'...' if len(bad) > 5 else ''} lie outside the joint limits minus the "
            f"{ik.config.limit_margin} rad margin"
        )
    return q0


def load_initial_states(path: Path) -> np.ndarray:
    """Initial joint states (n, 7) from a ``.npy`` array, or ``q[:, 0]`` of a trajectory set (dir or ``.npz``)."""
    path = Path(path)
    if path.suffix == ".npy":
        return load_q0_array(path, "q0 file", DOF)
    if not path.exists():
        raise MotioncompError(f"q0 file not found: {path}")
    return load_trajectories(path).q0.copy()


def generate_demonstrations(
    spec: str | Spec, n: int | None = None, seed: int = 0, q0: np.ndarray | None = None,
    dt: float = DEFAULT_DT, horizon: int = DEFAULT_HORIZON, progress: bool = True, workers: int = 1,
    max_error: float = MAX_ERROR, max_attempts: int = MAX_ATTEMPTS, ik_config: IKConfig | None = None,
) -> TrajectorySet:
    """Generate ``n`` demonstrations of ``spec`` (or one per row of ``q0`` (n, 7)) as a :class:`TrajectorySet`.

    ``q`` (n, horizon+1, 7) starts at the initial states; ``ee`` is the achieved end-effector
    path, ``label`` the mixture part, ``params`` the primitive parameters (NaN-padded). ``meta``
    records the robot, dt, horizon, spec, seed, version, tracking errors and rejections.
    """
    spec = parse_spec(spec) if isinstance(spec, str) else spec
    if horizon < 1:
        raise MotioncompError(f"horizon must be >= 1, got {horizon}")
    check_finite(dt, "dt", positive=True)
    check_seed(seed)
    if workers < 1:
        raise MotioncompError(f"workers must be >= 1, got {workers}")
    ik_config = IKConfig(dt=dt) if ik_config is None else replace(ik_config, dt=dt)
    ik = DiffIK(ik_config)
    if q0 is not None:
        q0 = _check_q0(q0, ik)
        if n is not None and n != len(q0):
            raise MotioncompError(f"n={n} does not match the {len(q0)} initial states in q0")
        n = len(q0)
    if n is None or n <= 0:
        raise MotioncompError(f"n must be a positive number of demonstrations, got {n}")
    check_memory(demonstrations_bytes(n, horizon, workers), f"generating {n} demonstrations of {horizon + 1} states")
    seqs = np.random.SeedSequence(seed).spawn(n)
    jobs = [(seqs[i], None if q0 is None else q0[i]) for i in range(n)]
    bar = tqdm(total=n, desc=f"generate {spec.canonical}", unit="demo", disable=not progress)
    demos: list[Demo] = []
    if workers == 1:
        jac = SiteJacobian(ik.model)
        for seq, q in jobs:
            demos.append(make_demo(spec, np.random.default_rng(seq), ik, horizon, q, max_error, max_attempts, jac))
            bar.update()
    else:
        ctx = multiprocessing.get_context(_start_method())
        init = (os.getpid(), spec.canonical, ik_config, horizon, max_error, max_attempts)
        pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker, initargs=init)
        try:
            for demo in pool.map(_work, jobs, chunksize=max(1, n // (8 * workers))):
                demos.append(demo)
                bar.update()
                fault_point("generate:demo")
        except BaseException:
            stop_pool(pool)  # an error or Ctrl-C: do not wait for the queued demonstrations
            raise
        pool.shutdown()
    bar.close()
    return _assemble(spec, demos, seed, dt, horizon, q0 is not None, max_error, ik_config)


def _assemble(spec: Spec, demos: list[Demo], seed: int, dt: float, horizon: int, given_q0: bool,
              max_error: float, ik_config: IKConfig) -> TrajectorySet:
    errors = np.array([d.max_error for d in demos])
    labels = np.array([d.label for d in demos], dtype=np.int64)
    rejected = np.array([d.rejected for d in demos])
    n, total = len(demos), len(demos) + int(rejected.sum())
    meta = {
        "robot": {"name": ROBOT_NAME, "model": MODEL_ENTRY, "ee_site": EE_SITE, "dof": DOF},
        "dt": dt,
        "L": horizon,
        "n": n,
        "spec": spec.canonical,
        "spec_description": spec.describe(),
        "label_names": spec.names,
        "param_names": spec.param_names,
        "seed": seed,
        "version": motioncomp.__version__,
        "initial_states": "given (--q0)" if given_q0 else {
            "start_box_m": [list(r) for r in workspace.START_BOX],
            "orientation": "home (gripper down) turned by a rotation vector uniform in +-noise per axis",
            "orientation_noise_rad": float(workspace.ORIENTATION_NOISE),
        },
        "ik": {"method": "mink differential IK (FrameTask + PostureTask, daqp)", **ik_config.__dict__},
        "max_error_m": max_error,
        "tracking_error_m": {"mean": float(errors.mean()), "p95": float(np.percentile(errors, 95)),
                             "max": float(errors.max())},
        "per_demo_max_error_m": errors.tolist(),
        "rejections": {
            "count": int(rejected.sum()),
            "rate": float(rejected.sum() / total),
            "per_part": {name: int(rejected[labels == i].sum()) for i, name in enumerate(spec.names)},
            "per_reason": {r: sum(d.reasons.count(r) for d in demos) for r in REASONS},
        },
        "singular_band": {"threshold": ik_config.singular_threshold,  # min_sigma None: damping (and band) off
                          "min_sigma": float(sigma) if np.isfinite(sigma := min(d.min_sigma for d in demos)) else None,
                          "redrawn": sum(d.reasons.count("singular_band") for d in demos)},
    }
    return TrajectorySet(
        q=np.stack([d.q for d in demos]), ee=np.stack([d.ee for d in demos]), label=labels,
        params=np.stack([d.params for d in demos]), meta=meta,
    )
