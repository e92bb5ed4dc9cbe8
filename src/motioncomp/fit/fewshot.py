"""The few-shot policy of DSE: a base policy fine-tuned on the k demonstrations; and the same DiT from scratch.

Fine-tuning (rather than training from scratch) keeps the base's DiT, schedule and
representation, so the result composes with the base policies, and starts from a network that
already knows smooth, feasible FR3 motions; k = 5 demonstrations are far too few to learn those
from scratch. Which base: :func:`motioncomp.fit.policies.fit_policies` takes the base policy whose
own samples fit the demonstrations best (lowest MMD-FK at the demonstrations' initial states).

The loop is the trainer's step (:mod:`motioncomp.diffusion.train`) without its EMA, resume and
validation: AdamW at a constant learning rate on batches drawn with replacement from the k
demonstrations, the base's loss weighting, gradient clipping at 1. The run directory it writes
is a normal policy run (``model.safetensors`` + ``config.json``) whose config records the base
and the fine-tuning settings under ``fewshot``. :func:`train_from_scratch` runs the same loop on a
freshly initialised network of the base's sizes: the baseline that knows only the k demonstrations.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from motioncomp.diffusion import checkpoint as ckpt
from motioncomp.diffusion.losses import DEFAULT_LOSS, loss_weights, weighted_mse
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet


@dataclass(frozen=True)
class FinetuneConfig:
    """Fine-tuning settings: optimiser steps, batch size (drawn with replacement), learning rate, seed."""

    steps: int = 200
    batch_size: int = 32
    lr: float = 1e-4
    seed: int = 0

    def to_dict(self) -> dict:
        """The settings as a JSON-able dict."""
        return dataclasses.asdict(self)


def _check(base, demos: TrajectorySet, c: FinetuneConfig) -> None:
    L, dof = base.signature["horizon"], base.event_shape[1]  # the trajectories' L, not the model's rows
    if demos.q.ndim != 3 or demos.q.shape[1:] != (L + 1, dof):
        raise MotioncompError(f"demonstrations have shape {demos.q.shape[1:]} per trajectory, the policies "
                              f"({L + 1}, {dof}) (horizon L = {L}, {dof} joints)")
    if len(demos) < 2:
        raise MotioncompError(f"few-shot training needs at least 2 demonstrations, got {len(demos)}")
    if c.steps <= 0 or c.batch_size <= 0 or not c.lr > 0:
        raise MotioncompError(f"fine-tuning needs steps, batch size and lr > 0, got {c}")


def finetune_policy(base_run: Path, demos: TrajectorySet, out: Path, config: FinetuneConfig = FinetuneConfig(),
                    device: str | torch.device = "cpu") -> dict:
    """Fine-tune the policy of ``base_run`` on ``demos``; writes a policy run directory at ``out``.

    Returns ``{"run_dir", "base", "k", "steps", "loss" (mean of the last 10% of steps), "seconds"}``.
    """
    base = ckpt.load_policy(Path(base_run), device)
    _check(base, demos, config)
    model = copy.deepcopy(base.model)
    return _train_on_demos(base, model, demos, out, config, {"base": str(Path(base_run).resolve())}, device)


def train_from_scratch(template_run: Path, demos: TrajectorySet, out: Path, config: FinetuneConfig,
                       device: str | torch.device = "cpu") -> dict:
    """Train the DiT of ``template_run`` from a fresh initialisation on ``demos`` alone; writes a run at ``out``.

    Only the template's sizes, schedule, representation and loss are kept (so the result composes with
    it), not its weights: the baseline that learns from the k demonstrations and nothing else. The
    network is initialised from ``config.seed``. Returns the same dict as :func:`finetune_policy`.
    """
    template = ckpt.load_policy(Path(template_run), device)
    _check(template, demos, config)
    with torch.random.fork_rng(devices=[]):  # nn.init draws from the global RNG
        torch.manual_seed(config.seed)
        model = ckpt.build_model(template.config).to(device)
    return _train_on_demos(template, model, demos, out, config, {"base": None, "from_scratch": True}, device)


def _train_on_demos(base, model: torch.nn.Module, demos: TrajectorySet, out: Path, config: FinetuneConfig,
                    info: dict, device) -> dict:
    rep, schedule, cfg = base.representation, base.schedule, base.config
    x = torch.from_numpy(rep.encode(demos.q)).float().to(device)
    cond = torch.from_numpy(rep.normalise_obs(demos.q0)).float().to(device)
    model = model.train().requires_grad_(True)
    weights = loss_weights(schedule, cfg.get("train", {}).get("loss", DEFAULT_LOSS)).to(device)
    optimiser = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=0.0)
    gen = torch.Generator().manual_seed(config.seed)
    losses, t0 = [], time.perf_counter()
    for _ in range(config.steps):
        idx = torch.randint(0, len(x), (config.batch_size,), generator=gen).to(device)
        t = torch.randint(0, schedule.T, (config.batch_size,), generator=gen).to(device)
        noise = torch.randn((config.batch_size, *x.shape[1:]), generator=gen).to(device)
        loss = weighted_mse(model(schedule.add_noise(x[idx], noise, t), t, cond[idx]), noise, weights[t])
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        optimiser.step()
        losses.append(float(loss.detach()))
    seconds = time.perf_counter() - t0
    digest = hashlib.sha256(np.ascontiguousarray(demos.q, dtype=np.float64).tobytes()).hexdigest()
    info = {**info, "k": len(demos), "demos_sha256": digest, **config.to_dict()}
    dataset = {**cfg.get("dataset", {}), "n": len(demos), "sha256": digest, "meta": dict(demos.meta)}
    step = config.steps + (0 if info.get("from_scratch") else int(cfg.get("step", 0)))
    Path(out).mkdir(parents=True, exist_ok=True)
    ckpt.save_weights(Path(out), model.eval(), {k: v for k, v in cfg.items() if k not in ("format", "version")}
                      | {"dataset": dataset, "fewshot": info, "step": step})
    tail = losses[-max(1, config.steps // 10):]
    return {"run_dir": str(out), "base": info["base"], "k": len(demos), "steps": config.steps, "loss": float(np.mean(tail)),
            "seconds": seconds}
