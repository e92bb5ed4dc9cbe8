"""ε-prediction DDPM training of a DiT-1D policy on one dataset, on top of ``accelerate``.

One step: draw a batch of training trajectories, a step t ~ U{0..T-1} and noise ε, form
x_t = sqrt(ᾱ_t) x0 + sqrt(1 - ᾱ_t) ε and regress ε with MSE. AdamW with warm-up then cosine
decay, gradient clipping and an EMA of the weights (the EMA is what gets saved for sampling).
All randomness comes from one ``torch.Generator`` per process, saved with the training state, so
``--resume`` reproduces the uninterrupted run step for step (same device and thread count).
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from motioncomp import __version__
from motioncomp.data.split import DEFAULT_SPLIT_SEED, DEFAULT_VAL_FRACTION, split_indices
from motioncomp.device import resolve_device
from motioncomp.diffusion import checkpoint as ckpt
from motioncomp.diffusion.eps_model import EpsModel
from motioncomp.diffusion.representation import DEFAULT_CLIP, DEFAULT_KIND, DEFAULT_SCALE, Representation
from motioncomp.diffusion.schedule import Schedule, ScheduleConfig
from motioncomp.errors import MotioncompError
from motioncomp.io import TrajectorySet, atomic_write_text, load_trajectories
from motioncomp.model.dit import DiT1D
from motioncomp.model.presets import get_preset
from motioncomp.robot.fr3 import DOF, ROBOT_NAME

# Settings that may change on --resume; every other one must match the run being resumed.
RESUMABLE = ("steps", "device", "threads", "log_every", "val_every", "save_every")


@dataclass
class TrainConfig:
    """Training settings; ``None`` means the preset's default."""

    preset: str = "cpu"
    steps: int | None = None
    batch_size: int | None = None
    lr: float | None = None
    weight_decay: float = 0.01
    warmup: int = 100
    ema_decay: float = 0.999
    grad_clip: float = 1.0
    val_fraction: float = DEFAULT_VAL_FRACTION
    split_seed: int = DEFAULT_SPLIT_SEED
    seed: int = 0
    device: str = "auto"
    threads: int | None = None  # CPU threads for torch (None: torch's default, all cores)
    log_every: int = 25
    val_every: int = 250
    save_every: int = 500
    parameterisation: str = "v"  # how the DiT's output becomes ε; see motioncomp.diffusion.eps_model
    loss: str = "v"  # "eps": plain ε-MSE; "v": ε-MSE / ᾱ_t (= v-MSE); see loss_weights
    scale: float = DEFAULT_SCALE
    clip_range: float = DEFAULT_CLIP
    representation: str = DEFAULT_KIND  # delta_q, bspline or bspline:K; see motioncomp.diffusion.representation
    schedule: ScheduleConfig = field(default_factory=ScheduleConfig)

    def resolved(self) -> "TrainConfig":
        """A copy with the preset's defaults filled in, checked."""
        p = get_preset(self.preset)
        c = dataclasses.replace(self, steps=p.steps if self.steps is None else self.steps,
                                batch_size=p.batch_size if self.batch_size is None else self.batch_size,
                                lr=p.lr if self.lr is None else self.lr)
        if c.threads is not None and c.threads <= 0:
            raise MotioncompError(f"threads must be > 0, got {c.threads}")
        for name in ("steps", "batch_size", "log_every", "val_every", "save_every"):
            if getattr(c, name) <= 0:
                raise MotioncompError(f"{name.replace('_', '-')} must be > 0, got {getattr(c, name)}")
        if not c.lr > 0:
            raise MotioncompError(f"lr must be > 0, got {c.lr}")
        return c

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["schedule"] = self.schedule.to_dict()
        return d


def lr_at(step: int, c: TrainConfig) -> float:
    """Linear warm-up over ``warmup`` steps, then cosine decay to 10% at ``steps``."""
    if step < c.warmup:
        return c.lr * (step + 1) / c.warmup
    progress = min(1.0, (step - c.warmup) / max(1, c.steps - c.warmup))
    return c.lr * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * progress)))


def check_dataset(ts: TrajectorySet, patch: int, where: str) -> None:
    """Shape checks with one-line errors: (N >= 2, L+1, 7), L a multiple of the patch size."""
    N, L1, dof = ts.q.shape
    if dof != DOF:
        raise MotioncompError(f"{where}: trajectories have {dof} joints, the FR3 has {DOF}")
    if N < 2:
        raise MotioncompError(f"{where}: need at least 2 trajectories to train, got {N}")
    if L1 < 2 or (L1 - 1) % patch:
        raise MotioncompError(f"{where}: horizon L = {L1 - 1} must be a positive multiple of the patch size {patch}")


def dataset_info(ts: TrajectorySet, path: Path, c: TrainConfig, n_train: int, n_val: int) -> dict:
    """What config.json records about the training data (its metadata and a content hash)."""
    digest = hashlib.sha256(np.ascontiguousarray(ts.q, dtype=np.float64).tobytes()).hexdigest()
    return {"path": str(Path(path).resolve()), "sha256": digest, "n": len(ts), "n_train": n_train, "n_val": n_val,
            "val_fraction": c.val_fraction, "split_seed": c.split_seed, "meta": ts.meta}


def _build(model_config, schedule: Schedule, parameterisation: str, seed: int) -> EpsModel:
    # nn.init draws from the global RNG: seed it inside fork_rng so the caller's state is untouched.
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return EpsModel(DiT1D(model_config), schedule, parameterisation)


def _check_resume(stored: dict, run_config: dict, run_dir: Path) -> None:
    for key in ("model", "schedule", "representation", "parameterisation"):
        if stored.get(key) != run_config[key]:
            raise MotioncompError(f"cannot resume {run_dir}: its {key} config differs from this one")
    if stored["dataset"]["sha256"] != run_config["dataset"]["sha256"]:
        raise MotioncompError(f"cannot resume {run_dir}: it was trained on different data ({stored['dataset']['path']})")
    for k, v in run_config["train"].items():
        if k not in RESUMABLE and stored["train"].get(k) != v:
            raise MotioncompError(f"cannot resume {run_dir}: train setting '{k}' was {stored['train'].get(k)}, now {v}")


def _truncate_log(path: Path, step: int) -> None:
    """Keep the log lines up to ``step`` (drops a half-written last line and steps after the save)."""
    if not path.exists():
        return
    keep = []
    for line in path.read_text().splitlines():
        try:
            if json.loads(line)["step"] <= step:
                keep.append(line)
        except (json.JSONDecodeError, KeyError, TypeError):
            continue
    atomic_write_text(path, "".join(l + "\n" for l in keep))


LOSSES = ("v", "eps")


def loss_weights(schedule: Schedule, loss: str) -> torch.Tensor:
    """Per-step weights of the ε-MSE: 1 (``eps``) or 1/ᾱ_t (``v``).

    With the ``v`` parameterisation, ||ε_θ - ε||² / ᾱ_t = ||F - v||²: every noise level counts
    alike in v-space. Plain ε-MSE weights the v-error by ᾱ_t, about 0.01 and below for t >= 90,
    which is where a mixture's modes separate (trajectories of 64 x 7 numbers that differ by O(1)
    are told apart at an SNR of ~1e-2); measured on reach+x|reach+y, ε-MSE left the mode shares
    10 points off (58.6% or 41.7% instead of ~50%). Only meaningful with ``parameterisation="v"``.
    """
    if loss not in LOSSES:
        raise MotioncompError(f"unknown loss '{loss}' (valid: {', '.join(LOSSES)})")
    ab = schedule.alphas_cumprod
    return (1.0 / ab if loss == "v" else torch.ones_like(ab)).float()


def weighted_mse(pred: torch.Tensor, target: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    """mean over the batch of w_b * mean((pred_b - target_b)^2)."""
    return (w * (pred - target).square().mean(dim=(1, 2))).mean()


@torch.no_grad()
def validation_loss(model: torch.nn.Module, schedule: Schedule, x: torch.Tensor, cond: torch.Tensor,
                    weights: torch.Tensor, seed: int = 1234, repeats: int = 4) -> float:
    """The training loss on (x, cond) at fixed draws of t and noise (the same every call, so curves are comparable)."""
    g = torch.Generator().manual_seed(seed)
    x, cond = x.repeat(repeats, 1, 1), cond.repeat(repeats, 1)
    t = torch.randint(0, schedule.T, (x.shape[0],), generator=g).to(x.device)
    noise = torch.randn(x.shape, generator=g).to(x.device)
    was_training = model.training
    model.eval()
    loss = weighted_mse(model(schedule.add_noise(x, noise, t), t, cond), noise, weights[t]).item()
    model.train(was_training)
    return loss


def train_policy(data: Path, out: Path, config: TrainConfig = TrainConfig(), *, resume: bool = False,
                 progress: bool = True) -> dict:
    """Train (or with ``resume`` continue) a policy on the trajectory set ``data``; writes the run dir ``out``.

    Returns a summary: run_dir, step, loss (last logged window), val_loss, seconds, samples_per_s.
    """
    c = config.resolved()
    threads = torch.get_num_threads()
    if c.threads is not None:
        torch.set_num_threads(c.threads)
    try:
        return _train(c, Path(data), Path(out), resume, progress)
    finally:
        torch.set_num_threads(threads)


def _train(c: TrainConfig, data: Path, out: Path, resume: bool, progress: bool) -> dict:
    from accelerate import Accelerator

    preset = get_preset(c.preset)
    ts = load_trajectories(data)
    check_dataset(ts, preset.patch, str(data))
    accelerator = Accelerator(cpu=resolve_device(c.device).type == "cpu")
    device, main = accelerator.device, accelerator.is_main_process

    rep = Representation.for_robot(c.scale, c.clip_range, kind=c.representation, horizon=ts.horizon)
    schedule = Schedule(c.schedule)
    weights = loss_weights(schedule, c.loss).to(device)
    train_idx, val_idx = split_indices(len(ts), c.val_fraction, c.split_seed)
    x_all = torch.from_numpy(rep.encode(ts.q)).float()
    c_all = torch.from_numpy(rep.normalise_obs(ts.q0)).float()
    x_train, c_train = x_all[train_idx].to(device), c_all[train_idx].to(device)
    x_val, c_val = x_all[val_idx].to(device), c_all[val_idx].to(device)
    model_config = preset.model_config(rep.rows(ts.horizon), DOF)
    run_config = {
        "preset": c.preset, "model": model_config.to_dict(), "parameterisation": c.parameterisation,
        "schedule": c.schedule.to_dict(),
        "representation": rep.to_dict(), "horizon": ts.horizon, "dof": DOF,
        "robot": ts.meta.get("robot", ROBOT_NAME), "dataset": dataset_info(ts, data, c, len(train_idx), len(val_idx)),
        "train": c.to_dict(), "package_version": __version__,
    }

    model = _build(model_config, schedule, c.parameterisation, c.seed).to(device)
    ema = copy.deepcopy(model).requires_grad_(False)
    optimizer = torch.optim.AdamW(model.parameters(), lr=c.lr, weight_decay=c.weight_decay, foreach=True)
    gen = torch.Generator().manual_seed(c.seed * 1000 + accelerator.process_index)
    step = 0
    if resume:
        stored = ckpt.read_config(out)
        _check_resume(stored, run_config, out)
        state = ckpt.load_train_state(out)
        model.load_state_dict(state["model"])
        ema.load_state_dict(state["ema"])
        optimizer.load_state_dict(state["optimizer"])
        step = int(state["step"])
        if accelerator.process_index == 0:
            gen.set_state(state["generator"])
        else:  # other ranks: a fresh stream that depends on where we resume
            gen.manual_seed(c.seed * 1000 + accelerator.process_index + 7919 * step)
        if main:
            _truncate_log(out / ckpt.LOG_FILE, step)
    elif (out / ckpt.CONFIG_FILE).exists() or (out / ckpt.STATE_FILE).exists():
        raise MotioncompError(f"{out} already holds a run: pass --resume to continue it, or choose another --out")
    model, optimizer = accelerator.prepare(model, optimizer)
    raw = accelerator.unwrap_model(model)
    params, ema_params = list(raw.parameters()), list(ema.parameters())

    def save() -> None:
        if not main:
            return
        ckpt.save_train_state(out, {"step": step, "model": raw.state_dict(), "ema": ema.state_dict(),
                                    "optimizer": optimizer.state_dict(), "generator": gen.get_state(),
                                    "window": window.detach().cpu().clone(), "window_n": window_n})
        ckpt.save_weights(out, ema, {**run_config, "step": step})

    # The running sum of the current log window is part of the state, so a resumed log is identical.
    window, window_n = torch.zeros((), device=device), 0
    if resume:
        window, window_n = state["window"].to(device), int(state["window_n"])
    if main:
        out.mkdir(parents=True, exist_ok=True)
        if not resume:
            atomic_write_text(out / ckpt.LOG_FILE, "")
            save()  # step 0: the run dir is valid (and resumable) from the start
    log = open(out / ckpt.LOG_FILE, "a") if main else None
    bar = tqdm(total=c.steps, initial=step, desc=f"train {out.name}", disable=not (progress and main), unit="step")
    n_train, B, t0, start_step = x_train.shape[0], c.batch_size, time.perf_counter(), step
    last_loss, val_loss = float("nan"), float("nan")
    model.train()
    try:
        while step < c.steps:
            idx = torch.randint(0, n_train, (B,), generator=gen).to(device)
            t = torch.randint(0, schedule.T, (B,), generator=gen).to(device)
            noise = torch.randn((B,) + x_train.shape[1:], generator=gen).to(device)
            x0 = x_train[idx]
            loss = weighted_mse(model(schedule.add_noise(x0, noise, t), t, c_train[idx]), noise, weights[t])
            optimizer.zero_grad(set_to_none=True)
            accelerator.backward(loss)
            accelerator.clip_grad_norm_(model.parameters(), c.grad_clip)
            lr = lr_at(step, c)
            for group in optimizer.param_groups:
                group["lr"] = lr
            optimizer.step()
            decay = min(c.ema_decay, (1 + step) / (10 + step))
            torch._foreach_lerp_(ema_params, params, 1.0 - decay)
            step += 1
            window += loss.detach()
            window_n += 1
            bar.update(1)
            if step % c.log_every == 0 or step == c.steps:
                last_loss = (window / window_n).item()
                if not math.isfinite(last_loss):
                    raise MotioncompError(f"training diverged at step {step}: loss {last_loss} (try a lower --lr)")
                window.zero_()
                window_n = 0
                rec = {"step": step, "loss": last_loss, "lr": lr, "elapsed_s": round(time.perf_counter() - t0, 3)}
                if len(val_idx) and (step % c.val_every == 0 or step == c.steps):
                    val_loss = rec["val_loss"] = validation_loss(ema, schedule, x_val, c_val, weights)
                if log:
                    log.write(json.dumps(rec) + "\n")
                    log.flush()
                bar.set_postfix(loss=f"{last_loss:.4f}", val=f"{val_loss:.4f}")
            if step % c.save_every == 0 or step == c.steps:
                save()
    finally:
        bar.close()
        if log:
            log.close()
    accelerator.wait_for_everyone()
    seconds = time.perf_counter() - t0
    done = step - start_step
    return {"run_dir": str(out), "step": step, "loss": last_loss, "val_loss": val_loss, "seconds": seconds,
            "samples_per_s": done * B * accelerator.num_processes / seconds if done else 0.0}
