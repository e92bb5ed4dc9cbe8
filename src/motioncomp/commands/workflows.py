"""Command workflows: load checkpoints, sample or compose them, save a trajectory set; parse CLI strings.

Seeding is shared by ``motioncomp sample`` and ``motioncomp compose``: q0 =
``resolve_obs(obs, n, seed)``, the noise comes from ``torch.Generator().manual_seed(seed)`` and
the policies see q0 as float32, so one policy with weight 1 under ddpm composes to exactly what
``motioncomp sample`` gives. Weights are validated in one place, by the
:class:`~motioncomp.sampling.composition.Composition` they build.

Every trajectory set a command writes says how many of its trajectories leave the FR3's joint
limits (``meta["outside_joint_limits"]``), with a warning when any do; ``evaluate`` and ``plot``
warn about inputs that leave them. torch is imported inside the functions that need it.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Literal, Sequence

import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet, load_trajectories, save_trajectories
from motioncomp.runtime.resources import check_memory, sampling_bytes
from motioncomp.sampling.registry import COMPOSE_CHOICES, check_options, get_sampler
from motioncomp.runtime.values import warn

if TYPE_CHECKING:
    import torch

    from motioncomp.commands.scenes import ConstraintRequest

    from motioncomp.sampling.composition import Composition


def record_limits(ts: TrajectorySet, what: str) -> int:
    """Count ``ts``'s trajectories outside the joint limits into ``ts.meta["outside_joint_limits"]``; warn if any."""
    count, excess = ts.outside_limits()
    ts.meta["outside_joint_limits"] = {"count": count, "max_excess_rad": round(excess, 6)}
    if count:
        warn(f"{count} of {len(ts)} {what} leave the FR3's joint limits (by up to {excess:.3f} rad); "
             "the count is in the file's metadata (outside_joint_limits)")
    return count


def warn_limits(ts: TrajectorySet, path: Path) -> None:
    """Warn when trajectories of the input ``path`` leave the joint limits."""
    count, excess = ts.outside_limits()
    if count:
        warn(f"{count} of {len(ts)} trajectories in {path} leave the FR3's joint limits (by up to {excess:.3f} rad)")


def evaluate_files(a: Path, b: Path, *, json: Path | None = None, bootstrap: int = 0, **kwargs) -> dict:
    """``motioncomp evaluate``: load both sets (warning about joint limits), check the bootstrap fits in
    memory, evaluate (:func:`motioncomp.metrics.evaluate.evaluate_sets`) and write ``json`` if given.
    A set that carries a scene (``meta["constraints"]``) gets its clearance and collision rate under
    ``result["scene"]["a"|"b"]`` (:func:`motioncomp.commands.scenes.scene_summary`)."""
    from motioncomp.commands.checks import check_bootstrap_memory
    from motioncomp.metrics.evaluate import evaluate_sets, write_evaluation

    sets = [load_trajectories(p) for p in (a, b)]
    for ts, p in zip(sets, (a, b)):
        warn_limits(ts, p)
    check_bootstrap_memory(bootstrap, len(sets[0]), len(sets[1]))
    from motioncomp.commands.scenes import scene_summary

    result = evaluate_sets(*sets, bootstrap=bootstrap, **kwargs) | {"a": str(a), "b": str(b)}
    scenes = {k: s for k, ts in zip("ab", sets) if (s := scene_summary(ts.meta, ts.q)) is not None}
    if scenes:
        result["scene"] = scenes
    if json is not None:
        write_evaluation(json, result)
    return result


def _check_steps(n: int, steps: int | None) -> None:
    if n <= 0:
        raise MotioncompError(f"--n must be > 0, got {n}")
    if steps is not None and steps <= 0:
        raise MotioncompError(f"--steps must be > 0, got {steps}")


def sample_to_file(run_dir: Path, out: Path, *, obs: str = "home", n: int = 100, sampler: str = "ddpm",
                   steps: int | None = None, options: dict | None = None, seed: int = 0, device: str = "auto",
                   progress: bool = True, precision: str = "fp32", backend: str = "torch",
                   constraints: ConstraintRequest | None = None) -> Path:
    """``motioncomp sample``: load a run (``backend``: see :mod:`motioncomp.commands.backends`), resolve ``obs``,
    sample with ``sampler`` and its ``options`` (the fields of its options dataclass) and save a trajectory set
    at ``out``; ``constraints``: sample the policy times them and record the scene (:mod:`motioncomp.commands.scenes`)."""
    from motioncomp.commands.backends import backend_device, load_expert, settle_backend
    from motioncomp.sampling.obs import resolve_obs
    from motioncomp.commands.scenes import candidate_starts, constrained, constrained_record, keep_best
    from motioncomp.sampling.rollout import sample_policy

    _check_steps(n, steps)
    check_options(sampler, options or {})
    dev = backend_device(device, backend, precision)
    policy = load_expert(run_dir, dev, backend)
    k = 1 if constraints is None else constraints.select
    check_memory(sampling_bytes(n * k, policy.config["model"]), f"sampling --n {n}", "sample in smaller batches")
    q0 = candidate_starts(resolve_obs(obs, n, seed, dof=policy.representation.dof), constraints)
    backend, (policy,), precision = settle_backend(backend, [policy], [run_dir], dev, precision, sampler,
                                                   constraints is not None)
    den, end = (None, None) if constraints is None else constrained(policy, policy, constraints, q0, seed, sampler)
    ts = sample_policy(policy, q0, sampler=sampler, steps=steps, seed=seed, options=options, progress=progress,
                       precision=precision, meta={"run_dir": str(Path(run_dir).resolve()), "obs": obs}
                       | ({"backend": backend} if backend != "torch" else {}), denoiser=den)
    if constraints is not None:
        ts = keep_best(ts, constraints)
        ts.meta["constraints"] = constrained_record(constraints, ts.q, end)
    record_limits(ts, "samples")
    save_trajectories(Path(out), ts)
    return Path(out)


def _check_compose(runs: Sequence[Path], sampler: str, n: int, steps: int | None, options: dict) -> None:
    """One-line errors for a compose request, before any checkpoint is loaded."""
    if not runs:
        raise MotioncompError("compose needs at least one run directory")
    if sampler not in COMPOSE_CHOICES:
        raise MotioncompError(f"unknown sampler '{sampler}' (valid: {', '.join(COMPOSE_CHOICES)})")
    _check_steps(n, steps)
    # interpolate-config samples each policy with ddpm
    check_options("ddpm" if sampler == "interpolate-config" else sampler, options)


def composition_meta(comp: Composition, runs: Sequence[Path], weights: Sequence[float], *, sampler: str,
                     steps: int | None, seed: int, obs: str, n: int) -> dict:
    """What a composed trajectory set records: runs, weights (given and normalised), mode, sampler, seed, ...."""
    policies = comp.denoisers
    data_meta = [p.config.get("dataset", {}).get("meta", {}) for p in policies]
    label = ", ".join(f"{w:g}*{m.get('spec') or r.name}" for w, m, r in zip(comp.weights, data_meta, runs))
    return {
        "kind": "composition", "runs": [str(r.resolve()) for r in runs], "weights": [float(w) for w in weights],
        "normalised_weights": comp.weights, "mode": comp.mode, "sampler": sampler, "steps": steps, "seed": seed, "obs": obs, "n": int(n), "robot": policies[0].config.get("robot"),
        "L": policies[0].signature["horizon"], "dt": data_meta[0].get("dt"), "specs": [m.get("spec") for m in data_meta],
        "spec": f"{comp.mode}({label})" if sampler != "interpolate-config" else f"interpolate-config({label})",
        "batching": [g.kind for g in comp.groups],
    }


def compose_policies(runs: Sequence[Path], weights: Sequence[float] | None = None, *,
                     mode: Literal["blend", "product"] = "blend",
                     sampler: str = "ddpm", n: int = 100, obs: str = "home", seed: int = 0,
                     steps: int | None = None, options: dict | None = None, device: str = "auto", progress: bool = False,
                     precision: str = "fp32", weights_from: Path | None = None,
                     backend: str = "torch", constraints: ConstraintRequest | None = None) -> TrajectorySet:
    """Sample ``n`` trajectories from the composition of the policies in ``runs`` (weights default to equal).

    ``weights_from`` names a FIT.json (``motioncomp fit``) whose weights to use; it must match ``runs``.

    ``precision`` is the networks' (``fp32`` or ``bf16``, see ``motioncomp.sampling.steps``).
    ``sampler`` is a registered sampler or ``interpolate-config``; ``options`` are the sampler's (the fields of its
    options dataclass, e.g. ``{"mcmc_steps": 4}`` for ula).
    ``backend`` ``onnxruntime`` loads ONNX export directories instead of runs (:mod:`motioncomp.commands.backends`).
    The returned set's ``meta`` records the composition (:func:`composition_meta`), the precision and, under the
    sampler's name, its options with defaults filled in. ``constraints``: compose with them too and record the
    scene, clearances and collisions under ``meta["constraints"]``.
    """
    import torch

    from motioncomp.commands.backends import backend_device, load_expert, settle_backend
    from motioncomp.sampling.composition import Composition
    from motioncomp.sampling.obs import resolve_obs

    runs, options = [Path(r) for r in runs], dict(options or {})
    _check_compose(runs, sampler, n, steps, options)
    if constraints is not None and sampler == "interpolate-config":
        raise MotioncompError("interpolate-config takes no constraints (--scene, --obstacle, --table, --goal)")
    if weights_from is not None:
        from motioncomp.fit.policies import weights_from_fit

        weights, mode = weights_from_fit(weights_from, runs, weights, mode)
    weights = [1.0] * len(runs) if weights is None else list(weights)
    dev = backend_device(device, backend, precision)
    names = [str(r) for r in runs]
    comp = Composition([load_expert(r, dev, backend, len(runs) == 1) for r in runs], weights, mode, names=names)
    k = 1 if constraints is None else constraints.select
    check_memory(sampling_bytes(n * k, comp.denoisers[0].config["model"], len(runs), int(options.get("particles", 1))),
                 f"composing --n {n}", "sample in smaller batches")
    q0 = resolve_obs(obs, n, seed, dof=comp.denoisers[0].representation.dof)
    chosen, experts, precision = settle_backend(backend, comp.denoisers, runs, dev, precision, sampler,
                                                constraints is not None)
    if any(a is not b for a, b in zip(experts, comp.denoisers)):  # auto swapped a run for its ONNX export
        comp = Composition(experts, weights, mode, names=names)
    backend = chosen
    generator = torch.Generator().manual_seed(seed)
    meta = composition_meta(comp, runs, weights, sampler=sampler, steps=steps, seed=seed, obs=obs, n=n)
    meta["precision"] = precision
    if backend != "torch":
        meta["backend"] = backend
    if weights_from is not None:
        meta["weights_from"] = str(Path(weights_from).resolve())
    if sampler == "interpolate-config":
        from motioncomp.sampling.baselines import interpolate_config

        q = interpolate_config(comp, q0, generator=generator, steps=steps, progress=progress, precision=precision)
        return TrajectorySet.from_joints(q, meta=meta | {"baseline_sampler": "ddpm"})
    if constraints is None:
        return sample_composition(comp, q0, generator, meta, sampler=sampler, steps=steps, options=options,
                                  device=dev, progress=progress, precision=precision)
    from motioncomp.commands.scenes import candidate_starts, constrained, constrained_record, keep_best

    q0 = candidate_starts(q0, constraints)
    full, end = constrained(comp, comp.denoisers[0], constraints, q0, seed, sampler)
    ts = keep_best(sample_composition(full, q0, generator, meta, sampler=sampler, steps=steps, options=options,
                                      device=dev, progress=progress, precision=precision), constraints)
    ts.meta["constraints"] = constrained_record(constraints, ts.q, end)
    return ts


def sample_composition(comp: Composition, q0: np.ndarray, generator: torch.Generator, meta: dict, *,
                       sampler: str, steps: int | None, options: dict | None = None,
                       device: torch.device | str = "cpu", progress: bool = False,
                       precision: str = "fp32") -> TrajectorySet:
    """Sample ``comp`` at the initial states ``q0`` (float32 obs, noise from ``generator``) into a trajectory set
    whose ``meta`` is ``meta`` plus the sampler's resolved options under its name; what :func:`compose_policies`
    does once loaded."""
    import torch

    from motioncomp.sampling.rollout import to_trajectory_set
    from motioncomp.sampling.samplers import sample

    options = dict(options or {})
    meta[sampler] = asdict(get_sampler(sampler).resolve(comp.schedule.T, options))
    obs_t = torch.as_tensor(q0, dtype=torch.float32, device=device)
    stats: dict = {}
    x = sample(comp, len(q0), obs=obs_t, sampler=sampler, steps=steps, generator=generator,
               event_shape=comp.event_shape, device=device, progress=progress, precision=precision, stats=stats,
               **options)
    if stats:
        meta["sampler_stats"] = stats
    return to_trajectory_set(x, q0, comp.denoisers[0].representation, meta)


def compose_to_file(runs: Sequence[Path], out: Path, **kwargs) -> TrajectorySet:
    """:func:`compose_policies`, then save the trajectory set at ``out`` (``.npz``, or a dataset dir)."""
    ts = compose_policies(runs, **kwargs)
    record_limits(ts, "composed trajectories")
    save_trajectories(Path(out), ts)
    return ts
