"""Fitting trained policies: the MMD-FK objective at the demonstrations' initial states, FIT.json, content hashes.

``motioncomp fit`` is :func:`fit_to_file`; ``compose --weights-from FIT.json`` reads the weights
back with :func:`weights_from_fit`, which refuses a FIT.json whose policies' content hashes
(:func:`content_hash`: SHA-256 of ``model.safetensors`` then ``config.json``) differ from those given.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from motioncomp.fit.fewshot import FinetuneConfig, finetune_policy
from motioncomp.fit.objective import CRNObjective
from motioncomp.fit.optimise import DEFAULT_BUDGET, FitResult, check_budget, fit_weights
from motioncomp.metrics.mmd import DEFAULT_GAMMA, fk_points, points_to_features
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_json, read_json
from motioncomp.sampling.composition import MODES
from motioncomp.trajectories import TrajectorySet, load_trajectories

FIT_FORMAT = "motioncomp-fit/1"
FIT_LIMIT = 16 << 20  # bytes read at most of a FIT.json (ours are a few kB)


@dataclass(frozen=True)
class ObjectiveSettings:
    """The inner loop of a fit: samples per initial state, the (cheap) sampler and its levels, seed, gamma, and
    the networks' precision (``fp32`` or ``bf16``)."""

    samples_per_state: int = 8
    sampler: str = "ddpm"
    steps: int | None = 10
    seed: int = 0
    gamma: float = DEFAULT_GAMMA
    precision: str = "fp32"


def content_hash(run_dir: Path) -> str:
    """SHA-256 of a run's ``model.safetensors`` followed by its ``config.json``."""
    from motioncomp.diffusion.checkpoint import CONFIG_FILE, WEIGHTS_FILE

    h = hashlib.sha256()
    for name in (WEIGHTS_FILE, CONFIG_FILE):
        path = Path(run_dir) / name
        if not path.is_file():
            raise MotioncompError(f"no {name} in {run_dir}: not a policy run directory")
        h.update(path.read_bytes())
    return h.hexdigest()


def check_demos(demos: TrajectorySet, policy, where: str = "demonstrations") -> None:
    """One-line errors unless ``demos`` are >= 2 trajectories of the policy's horizon and dof."""
    L, dof = policy.signature["horizon"], policy.event_shape[1]  # the trajectories' L, not the model's rows
    if demos.q.ndim != 3 or demos.q.shape[2] != dof:
        raise MotioncompError(f"{where} have {demos.q.shape[-1]} joints per state, the policies {dof}")
    if demos.q.shape[1] != L + 1:
        raise MotioncompError(f"{where} have horizon L = {demos.q.shape[1] - 1}, the policies L = {L}")
    if len(demos) < 2:
        raise MotioncompError(f"fitting needs at least 2 demonstrations, {where} hold {len(demos)}")


def policy_objective(policies: Sequence, demos: TrajectorySet, mode: str, settings: ObjectiveSettings,
                     names: Sequence[str] | None = None) -> CRNObjective:
    """The MMD-FK objective of compositions of ``policies`` to ``demos``, sampled at the demos' initial states."""
    check_demos(demos, policies[0])
    if settings.samples_per_state <= 0:
        raise MotioncompError(f"samples per state must be > 0, got {settings.samples_per_state}")
    q0 = np.repeat(np.asarray(demos.q0, np.float64), settings.samples_per_state, axis=0)
    rep = policies[0].representation

    def features(x: torch.Tensor) -> np.ndarray:
        q = rep.decode(x.detach().to("cpu", torch.float64).numpy(), q0)
        return points_to_features(fk_points(q))

    obs = torch.as_tensor(q0, dtype=torch.float32, device=policies[0].device)
    return CRNObjective(policies, points_to_features(fk_points(demos.q)), features, mode=mode, obs=obs,
                        sampler=settings.sampler, steps=settings.steps, seed=settings.seed, gamma=settings.gamma,
                        names=names, precision=settings.precision)


def _check_request(runs: Sequence[Path], mode: str, budget: int) -> None:
    if not runs:
        raise MotioncompError("fit needs at least one policy run directory")
    if mode not in MODES:
        raise MotioncompError(f"unknown composition mode '{mode}' (valid: {', '.join(MODES)})")
    check_budget(budget)


def _demo_record(demos: TrajectorySet, path: Path | None) -> dict:
    digest = hashlib.sha256(np.ascontiguousarray(demos.q, dtype=np.float64).tobytes()).hexdigest()
    return {"path": None if path is None else str(Path(path).resolve()), "k": len(demos), "sha256": digest,
            "spec": demos.meta.get("spec")}


def fit_runs(runs: Sequence[Path], demos: TrajectorySet | Path, mode: str = "blend", *, include_fewshot: bool = False,
             budget: int = DEFAULT_BUDGET, settings: ObjectiveSettings = ObjectiveSettings(),
             fewshot_out: Path | None = None, finetune: FinetuneConfig = FinetuneConfig(),
             device: str = "cpu") -> dict:
    """Fit the composition weights of the policies in ``runs`` to ``demos``; returns the FIT document.

    With ``include_fewshot`` (DSE) every base policy is first scored alone, the best one is
    fine-tuned on the demos into ``fewshot_out`` (:func:`motioncomp.fit.fewshot.finetune_policy`)
    and the fit covers the base policies plus that few-shot policy (listed last).
    """
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.runtime.device import resolve_device

    runs = [Path(r) for r in runs]
    _check_request(runs, mode, budget)
    if include_fewshot and fewshot_out is None:
        raise MotioncompError("--include-fewshot needs a directory for the few-shot policy (fewshot_out)")
    demo_path = None if isinstance(demos, TrajectorySet) else Path(demos)
    demos = demos if isinstance(demos, TrajectorySet) else load_trajectories(demo_path)
    dev = resolve_device(device)
    policies = [load_policy(r, dev) for r in runs]
    names = [str(r) for r in runs]
    objective = policy_objective(policies, demos, mode, settings, names)  # checks demos and compatibility
    doc: dict = {"format": FIT_FORMAT, "mode": mode, "demos": _demo_record(demos, demo_path),
                 "objective": asdict(settings), "fewshot": None, "singles": None}
    t0 = time.perf_counter()
    if include_fewshot:
        singles = [objective(list(np.eye(len(runs))[i])) for i in range(len(runs))]
        best = int(np.argmin(singles))
        doc["singles"] = [{"run": str(r.resolve()), "mmd_fk": v} for r, v in zip(runs, singles)]
        doc["fewshot"] = finetune_policy(runs[best], demos, Path(fewshot_out), finetune, dev) | finetune.to_dict()
        runs = [*runs, Path(fewshot_out)]
        policies.append(load_policy(Path(fewshot_out), dev))
        objective = policy_objective(policies, demos, mode, settings, [*names, str(fewshot_out)])
    result: FitResult = fit_weights(objective, len(policies), mode, budget)
    doc |= {"weights": result.weights, "mmd_fk": result.value,
            "policies": [{"run": str(r.resolve()), "sha256": content_hash(r)} for r in runs],
            "optimiser": {"method": result.method, "budget": budget, "evaluations": result.evaluations},
            "trace": [{"weights": e["weights"], "mmd_fk": e["value"]} for e in result.trace],
            "seconds": round(time.perf_counter() - t0, 3)}
    return doc


def fit_to_file(runs: Sequence[Path], demos: Path, out: Path, **kwargs) -> dict:
    """:func:`fit_runs`, then write the FIT document to ``out`` (atomically; nothing is written on error)."""
    doc = fit_runs(runs, demos, **kwargs)
    atomic_write_json(Path(out), doc)
    return doc


def check_fit_document(doc, path: Path) -> dict:
    """``doc`` if it is a FIT document: a mode, finite numeric weights, one {run, sha256} entry per weight."""
    if not isinstance(doc, dict) or doc.get("format") != FIT_FORMAT:
        raise MotioncompError(f"{path} is not a motioncomp FIT.json (format {FIT_FORMAT})")
    weights, policies = doc.get("weights"), doc.get("policies")
    if doc.get("mode") not in MODES:
        raise MotioncompError(f"{path}: 'mode' must be one of {', '.join(MODES)}, got {doc.get('mode')!r}")
    if not isinstance(weights, list) or not weights or not all(
            isinstance(w, (int, float)) and not isinstance(w, bool) and math.isfinite(w) for w in weights):
        raise MotioncompError(f"{path}: 'weights' must be a list of finite numbers, got {weights!r:.80}")
    if not isinstance(policies, list) or not all(
            isinstance(e, dict) and isinstance(e.get("run"), str) and isinstance(e.get("sha256"), str) for e in policies):
        raise MotioncompError(f"{path}: 'policies' must be a list of {{run, sha256}} objects, got {policies!r:.80}")
    if len(weights) != len(policies):
        raise MotioncompError(f"{path}: {len(weights)} weights for {len(policies)} policies")
    return doc


def weights_from_fit(path: Path, runs: Sequence[Path], weights: Sequence[float] | None = None,
                     mode: str = "blend") -> tuple[list[float], str]:
    """The (weights, mode) of a FIT.json for ``runs``; one-line errors unless they are the fitted policies.

    ``runs`` must list the FIT's policies in its order with equal content hashes; ``weights`` must be
    None (the FIT gives them) and ``mode`` must be the FIT's.
    """
    doc = check_fit_document(read_json(Path(path), FIT_LIMIT, "FIT.json"), Path(path))
    if weights is not None:
        raise MotioncompError("give --weights or --weights-from, not both")
    fitted = doc["policies"]
    if len(fitted) != len(runs):
        raise MotioncompError(f"{path} was fitted for {len(fitted)} policies, got {len(runs)}")
    for i, (entry, run) in enumerate(zip(fitted, runs)):
        if content_hash(Path(run)) != entry["sha256"]:
            raise MotioncompError(f"{path} does not match policy {i + 1} ({run}): its content hash differs from "
                                  f"the fitted {entry['run']}")
    if doc["mode"] != mode:
        raise MotioncompError(f"{path} was fitted in {doc['mode']} mode: pass --mode {doc['mode']}")
    return [float(w) for w in doc["weights"]], doc["mode"]
