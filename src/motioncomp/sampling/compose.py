"""``motioncomp compose``: load policies, compose them, sample at q0 and save a trajectory set.

Seeding matches ``motioncomp sample``: q0 = ``resolve_obs(obs, n, seed)``, the noise comes from
``torch.Generator().manual_seed(seed)`` and the policies see q0 as float32, so one policy with
weight 1 under ddpm gives exactly what ``motioncomp sample`` gives.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal, Sequence

import numpy as np
import torch

from motioncomp.errors import MotioncompError
from motioncomp.io import TrajectorySet, save_trajectories
from motioncomp.sampling.composition import MODES, Composition

COMPOSE_SAMPLERS = ("ddpm", "ddim", "ula", "interpolate-config")


def parse_numbers(text: str, sep: str, what: str) -> list[float]:
    """``"0.5,0.5"`` -> [0.5, 0.5]; one-line error naming ``what`` otherwise."""
    try:
        return [float(v) for v in text.split(sep)]
    except ValueError:
        raise MotioncompError(f"{what} must be numbers separated by '{sep}', got '{text}'") from None


def parse_levels(text: str) -> tuple[int, int]:
    """``"0:49"`` -> (0, 49): the ULA level range."""
    parts = text.split(":")
    if len(parts) != 2 or not all(p.strip().lstrip("-").isdigit() for p in parts):
        raise MotioncompError(f"ULA levels must look like LO:HI (e.g. 0:49), got '{text}'")
    return int(parts[0]), int(parts[1])


def compose_policies(runs: Sequence[Path], weights: Sequence[float] | None = None, *,
                     mode: Literal["blend", "product"] = "blend",
                     sampler: Literal["ddpm", "ddim", "ula", "interpolate-config"] = "ddpm", n: int = 100,
                     obs: str = "home", seed: int = 0, steps: int | None = None, eta: float = 0.0,
                     ula: dict | None = None, device: str = "auto", progress: bool = False,
                     precision: str = "fp32") -> TrajectorySet:
    """Sample ``n`` trajectories from the composition of the policies in ``runs`` (weights default to equal).

    ``precision`` is the networks' (``fp32`` or ``bf16``, see ``motioncomp.sampling.steps``).
    ``ula`` holds ULA options (``mcmc_steps``, ``step_scale``, ``levels``, ``max_step``, ``stable``).
    The returned set's ``meta`` records the composition: runs, weights (given and normalised),
    mode, sampler, steps, eta, seed, obs and the ULA settings with defaults filled in.
    """
    from motioncomp.device import resolve_device
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.sampling.obs import resolve_obs

    runs = [Path(r) for r in runs]
    if not runs:
        raise MotioncompError("compose needs at least one run directory")
    if sampler not in COMPOSE_SAMPLERS:
        raise MotioncompError(f"unknown sampler '{sampler}' (valid: {', '.join(COMPOSE_SAMPLERS)})")
    if mode not in MODES:
        raise MotioncompError(f"unknown composition mode '{mode}' (valid: {', '.join(MODES)})")
    if steps is not None and steps <= 0:
        raise MotioncompError(f"--steps must be > 0, got {steps}")
    if eta != 0.0 and sampler != "ddim":
        raise MotioncompError(f"--eta applies to --sampler ddim only (got '{sampler}')")
    if ula and sampler != "ula":
        raise MotioncompError(f"ULA options {sorted(ula)} need --sampler ula (got '{sampler}')")
    weights = [1.0] * len(runs) if weights is None else list(weights)
    q0 = resolve_obs(obs, n, seed)
    dev = resolve_device(device)
    names = [str(r) for r in runs]
    policies = [load_policy(r, dev) for r in runs]
    comp = Composition(policies, weights, mode, names=names)
    generator = torch.Generator().manual_seed(seed)
    meta = _meta(policies, runs, weights, comp, sampler, steps, eta, seed, obs, n)
    meta["precision"] = precision
    if sampler == "interpolate-config":
        from motioncomp.robot.kinematics import default_fk
        from motioncomp.sampling.baselines import interpolate_config

        if mode != "blend":
            raise MotioncompError("interpolate-config averages trajectories: it needs --mode blend")
        q = interpolate_config(policies, weights, q0, generator=generator, steps=steps, names=names,
                               progress=progress, precision=precision)
        meta["baseline_sampler"] = "ddpm"
        return TrajectorySet(q=q, ee=np.asarray(default_fk().ee(q), dtype=np.float64), meta=meta)
    from motioncomp.sampling.rollout import to_trajectory_set
    from motioncomp.sampling.samplers import sample

    options = dict(ula or {})
    if sampler == "ula":
        from motioncomp.sampling.langevin import ula_settings

        meta["ula"] = ula_settings(comp.schedule.T, **options)
    obs_t = torch.as_tensor(q0, dtype=torch.float32, device=dev)
    x = sample(comp, n, obs=obs_t, sampler=sampler, steps=steps, eta=eta, generator=generator,
               event_shape=comp.event_shape, device=dev, progress=progress, precision=precision, **options)
    return to_trajectory_set(x, q0, policies[0].representation, meta)


def _meta(policies, runs, weights, comp: Composition, sampler, steps, eta, seed, obs, n) -> dict:
    data_meta = [p.config.get("dataset", {}).get("meta", {}) for p in policies]
    label = ", ".join(f"{w:g}*{m.get('spec') or r.name}" for w, m, r in zip(comp.weights, data_meta, runs))
    return {
        "kind": "composition", "runs": [str(r.resolve()) for r in runs], "weights": [float(w) for w in weights],
        "normalised_weights": comp.weights, "mode": comp.mode, "sampler": sampler, "steps": steps, "eta": eta,
        "seed": seed, "obs": obs, "n": int(n), "robot": policies[0].config.get("robot"),
        "L": policies[0].event_shape[0], "dt": data_meta[0].get("dt"), "specs": [m.get("spec") for m in data_meta],
        "spec": f"{comp.mode}({label})" if sampler != "interpolate-config" else f"interpolate-config({label})",
        "batching": [g.kind for g in comp.groups],
    }


def compose_to_file(runs: Sequence[Path], out: Path, **kwargs) -> TrajectorySet:
    """:func:`compose_policies`, then save the trajectory set at ``out`` (``.npz``, or a dataset dir)."""
    ts = compose_policies(runs, **kwargs)
    save_trajectories(Path(out), ts)
    return ts
