"""DDPM training of a DiT-1D policy on one dataset, on top of ``accelerate``.

One step: draw a batch of training trajectories, a step t ~ U{0..T-1} and noise ε, form
x_t = sqrt(ᾱ_t) x0 + sqrt(1 - ᾱ_t) ε and regress the network's ε (read out of an x0 estimate by default,
:mod:`motioncomp.diffusion.eps_model`) with the weighted ε-MSE of :mod:`motioncomp.diffusion.losses`
(the v-MSE's weights clipped at 5 for x0 models, v-MSE for v models). AdamW with warm-up then cosine
decay (:func:`lr_at`), gradient clipping and an EMA of the weights (the EMA is what gets saved for
sampling). All randomness comes from one
``torch.Generator`` per process, saved with the training state, so ``--resume`` reproduces the
uninterrupted run step for step (same device and thread count). SIGTERM and Ctrl-C are held until
the current step ends; the run is then saved at that step before the interrupt goes on.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import time
from pathlib import Path

import torch
from tqdm.auto import tqdm

from motioncomp import __version__
from motioncomp.data.split import split_indices
from motioncomp.diffusion import checkpoint as ckpt
from motioncomp.diffusion.eps_model import EpsModel
from motioncomp.diffusion.losses import loss_weights, validation_loss, weighted_mse
from motioncomp.diffusion.representation import Representation
from motioncomp.diffusion.schedule import Schedule
from motioncomp.diffusion.train_config import TrainConfig, lr_at
from motioncomp.diffusion.train_curves import Curves
from motioncomp.diffusion.train_data import check_dataset, check_resume, dataset_info, truncate_log
from motioncomp.diffusion.train_presets import get_train_preset
from motioncomp.model.dit import DiT1D
from motioncomp.robot.fr3 import DOF, ROBOT_NAME
from motioncomp.runtime.device import resolve_device
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.faults import fault_point
from motioncomp.runtime.files import atomic_write_json, atomic_write_text, remove_stale_temporaries
from motioncomp.runtime.interrupts import deferred
from motioncomp.trajectories import load_trajectories


def _build(model_config, schedule: Schedule, parameterisation: str, seed: int) -> EpsModel:
    # nn.init draws from the global RNG: seed it inside fork_rng so the caller's state is untouched.
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return EpsModel(DiT1D(model_config), schedule, parameterisation)


class _Data:
    """The encoded training and validation tensors of a dataset, the schedule, loss weights and the run config."""

    def __init__(self, c: TrainConfig, data: Path, device: torch.device):
        preset = get_train_preset(c.preset)
        ts = load_trajectories(data)
        check_dataset(ts, preset.model.patch, str(data))
        rep = Representation.for_robot(c.scale, c.clip_range, kind=c.representation, horizon=ts.horizon)
        self.schedule = Schedule(c.schedule)
        self.weights = loss_weights(self.schedule, c.loss).to(device)
        train_idx, val_idx = split_indices(len(ts), c.val_fraction, c.split_seed)
        x_all = torch.from_numpy(rep.encode(ts.q)).float()
        c_all = torch.from_numpy(rep.normalise_obs(ts.q0)).float()
        self.x_train, self.c_train = x_all[train_idx].to(device), c_all[train_idx].to(device)
        self.x_val, self.c_val = x_all[val_idx].to(device), c_all[val_idx].to(device)
        self.model_config = preset.model.model_config(rep.rows(ts.horizon), DOF)
        self.run_config = {
            "preset": c.preset, "model": self.model_config.to_dict(), "parameterisation": c.parameterisation,
            "schedule": c.schedule.to_dict(), "representation": rep.to_dict(), "horizon": ts.horizon, "dof": DOF,
            "robot": ts.meta.get("robot", ROBOT_NAME),
            "dataset": dataset_info(ts, data, c, len(train_idx), len(val_idx)),
            "train": c.to_dict(), "package_version": __version__}


class _Trainer:
    """Model, EMA, optimizer, generator, step and log window of one run; saves and restores them."""

    def __init__(self, c: TrainConfig, d: _Data, out: Path, accelerator, resume: bool):
        self.c, self.d, self.out, self.acc = c, d, out, accelerator
        self.main, device = accelerator.is_main_process, accelerator.device
        model = _build(d.model_config, d.schedule, c.parameterisation, c.seed).to(device)
        self.ema = copy.deepcopy(model).requires_grad_(False)
        optimizer = torch.optim.AdamW(model.parameters(), lr=c.lr, weight_decay=c.weight_decay, foreach=True)
        self.gen = torch.Generator().manual_seed(c.seed * 1000 + accelerator.process_index)
        self.step = 0
        # The running sum of the current log window is part of the state, so a resumed log is identical.
        self.window, self.window_n = torch.zeros((), device=device), 0
        if resume:
            self._restore(model, optimizer)
        elif (out / ckpt.CONFIG_FILE).exists() or (out / ckpt.STATE_FILE).exists():
            raise MotioncompError(f"{out} already holds a run: pass --resume to continue it, or choose another --out")
        self.model, self.optimizer = accelerator.prepare(model, optimizer)
        self.raw = accelerator.unwrap_model(self.model)
        self.params, self.ema_params = list(self.raw.parameters()), list(self.ema.parameters())

    def _restore(self, model: torch.nn.Module, optimizer) -> None:
        check_resume(ckpt.read_config(self.out), self.d.run_config, self.out)
        state = ckpt.load_train_state(self.out)
        model.load_state_dict(state["model"])
        self.ema.load_state_dict(state["ema"])
        optimizer.load_state_dict(state["optimizer"])
        self.step = int(state["step"])
        if self.acc.process_index == 0:
            self.gen.set_state(state["generator"])
        else:  # other ranks: a fresh stream that depends on where we resume
            self.gen.manual_seed(self.c.seed * 1000 + self.acc.process_index + 7919 * self.step)
        if self.main:
            truncate_log(self.out / ckpt.LOG_FILE, self.step)
        self.window, self.window_n = state["window"].to(self.acc.device), int(state["window_n"])

    def save(self) -> None:
        """Write the training state, then the EMA weights and config (main process only)."""
        if not self.main:
            return
        ckpt.save_train_state(self.out, {
            "step": self.step, "model": self.raw.state_dict(), "ema": self.ema.state_dict(),
            "optimizer": self.optimizer.state_dict(), "generator": self.gen.get_state(),
            "window": self.window.detach().cpu().clone(), "window_n": self.window_n})
        ckpt.save_weights(self.out, self.ema, {**self.d.run_config, "step": self.step})

    def train_step(self) -> float:
        """One optimisation step and EMA update; returns the learning rate used."""
        c, d, device, B = self.c, self.d, self.acc.device, self.c.batch_size
        idx = torch.randint(0, d.x_train.shape[0], (B,), generator=self.gen).to(device)
        t = torch.randint(0, d.schedule.T, (B,), generator=self.gen).to(device)
        noise = torch.randn((B,) + d.x_train.shape[1:], generator=self.gen).to(device)
        x0 = d.x_train[idx]
        loss = weighted_mse(self.model(d.schedule.add_noise(x0, noise, t), t, d.c_train[idx]), noise, d.weights[t])
        self.optimizer.zero_grad(set_to_none=True)
        self.acc.backward(loss)
        self.grad_norm = self.acc.clip_grad_norm_(self.model.parameters(), c.grad_clip)  # before clipping
        lr = lr_at(self.step, c)
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        self.optimizer.step()
        decay = min(c.ema_decay, (1 + self.step) / (10 + self.step))
        torch._foreach_lerp_(self.ema_params, self.params, 1.0 - decay)
        self.step += 1
        self.window += loss.detach()
        self.window_n += 1
        return lr

    def close_window(self, lr: float, t0: float) -> dict:
        """The log record of the finished window (mean loss, lr, elapsed, validation loss when due)."""
        loss = (self.window / self.window_n).item()
        if not math.isfinite(loss):
            reason = f"training diverged at step {self.step}: loss {loss}"
            if self.main:  # the run keeps its last weights, but sample and compose refuse it with this reason
                atomic_write_json(self.out / ckpt.DIVERGED_FILE, {"reason": reason, "step": self.step})
            raise MotioncompError(f"{reason} (try a lower --lr)")
        self.window.zero_()
        self.window_n = 0
        rec = {"step": self.step, "loss": loss, "lr": lr, "elapsed_s": round(time.perf_counter() - t0, 3)}
        c, d = self.c, self.d
        if len(d.x_val) and (self.step % c.val_every == 0 or self.step == c.steps):
            rec["val_loss"] = validation_loss(self.ema, d.schedule, d.x_val, d.c_val, d.weights)
        return rec


RUN_FILES = (ckpt.WEIGHTS_FILE, ckpt.CONFIG_FILE, ckpt.STATE_FILE, ckpt.LOG_FILE, ckpt.DIVERGED_FILE)


def train_policy(data: Path, out: Path, config: TrainConfig = TrainConfig(), *, resume: bool = False,
                 progress: bool = True, overwrite: bool = False, tensorboard: bool = True) -> dict:
    """Train (or with ``resume`` continue) a policy on the trajectory set ``data``; writes the run dir ``out``.

    ``overwrite`` deletes a run already in ``out`` and starts again; ``tensorboard``: curves (``train_curves``).
    Resuming a run past ``config.steps`` is an error; one exactly at it returns at once with ``already_done``.
    Returns a summary: run_dir, step, loss (last logged window), val_loss, seconds, samples_per_s.
    """
    c = config.resolved()
    if overwrite and not resume:
        for name in RUN_FILES:
            (Path(out) / name).unlink(missing_ok=True)
    threads = torch.get_num_threads()
    if c.threads is not None:
        torch.set_num_threads(c.threads)
    try:
        return _train(c, Path(data), Path(out), resume, progress, tensorboard)
    finally:
        torch.set_num_threads(threads)


def _train(c: TrainConfig, data: Path, out: Path, resume: bool, progress: bool, tensorboard: bool) -> dict:
    from accelerate import Accelerator

    accelerator = Accelerator(cpu=resolve_device(c.device).type == "cpu")
    c = dataclasses.replace(c, device=str(accelerator.device))  # record the device used, not the one asked for
    if accelerator.is_main_process and out.is_dir():
        remove_stale_temporaries(out, RUN_FILES)  # left by a process killed mid-write
    d = _Data(c, data, accelerator.device)
    tr = _Trainer(c, d, out, accelerator, resume)
    summary = {"run_dir": str(out), "step": tr.step, "loss": float("nan"), "val_loss": float("nan"), "seconds": 0.0,
               "samples_per_s": 0.0}
    if tr.step > c.steps:
        raise MotioncompError(f"{out} is already at step {tr.step}, past --steps {c.steps}: "
                              f"pass --steps above {tr.step} to train it further")
    if resume and tr.main and ckpt.read_config(out).get("step") != tr.step:
        tr.save()  # a kill between the state and the weights left them apart: bring the weights up to the state
    if resume and tr.step == c.steps:
        return summary | {"already_done": True}
    if tr.main:
        out.mkdir(parents=True, exist_ok=True)
        if not resume:
            atomic_write_text(out / ckpt.LOG_FILE, "")
            tr.save()  # step 0: the run dir is valid (and resumable) from the start
    curves = Curves(out, tensorboard and tr.main, resume, tr.step, c.batch_size * accelerator.num_processes)
    t0, start_step = time.perf_counter(), tr.step  # after the event writer's start, which is not training time
    summary.update(_loop(tr, c, out, progress, t0, curves))
    accelerator.wait_for_everyone()
    seconds = time.perf_counter() - t0
    done = tr.step - start_step
    return summary | {"step": tr.step, "seconds": seconds,
                      "samples_per_s": done * c.batch_size * accelerator.num_processes / seconds if done else 0.0}


def _loop(tr: _Trainer, c: TrainConfig, out: Path, progress: bool, t0: float, curves: Curves) -> dict:
    """Train to ``c.steps``, logging and saving; a signal saves the current step, then interrupts."""
    log = open(out / ckpt.LOG_FILE, "a") if tr.main else None
    bar = tqdm(total=c.steps, initial=tr.step, desc=f"train {out.name}", disable=not (progress and tr.main), unit="step")
    last_loss, val_loss = float("nan"), float("nan")
    tr.model.train()
    try:
        with deferred() as pending:
            while tr.step < c.steps:
                lr = tr.train_step()
                bar.update(1)
                if tr.step % c.log_every == 0 or tr.step == c.steps:
                    rec = tr.close_window(lr, t0)
                    last_loss, val_loss = rec["loss"], rec.get("val_loss", val_loss)
                    if log:
                        log.write(json.dumps(rec) + "\n")
                        log.flush()
                        curves.add(rec, float(tr.grad_norm))
                    bar.set_postfix(loss=f"{last_loss:.4f}", val=f"{val_loss:.4f}")
                if tr.step % c.save_every == 0 or tr.step == c.steps:
                    tr.save()
                fault_point("train:step")
                if pending.signum is not None:
                    tr.save()
                    pending.raise_now(f"saved {out} at step {tr.step}; --resume continues")
    finally:
        bar.close()
        curves.close()
        if log:
            log.close()
    return {"loss": last_loss, "val_loss": val_loss}
