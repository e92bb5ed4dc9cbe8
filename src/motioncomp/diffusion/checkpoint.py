"""The run directory of a policy: weights, config and the training state for ``--resume``.

- ``model.safetensors``: the EMA weights, which sampling uses;
- ``config.json``: model sizes and preset, schedule, representation, horizon, dof, robot, dataset
  metadata, training settings, step and package version;
- ``train_state.pt``: raw weights, EMA, optimizer, step and RNG state (``torch.save``);
- ``log.jsonl``: one JSON object per logged step (train loss, periodic validation loss).

Every file is written to a temp file and renamed, so a kill at any moment leaves the previous
save intact. Loading checks that ``config.json`` agrees with itself (:func:`check_config`), with
the weights' shapes and with what the weights file's header records about the config it was
saved with (sizes, parameterisation, representation, model config and :func:`config_hash`),
naming the field that does not. The training state is written first: if a kill separates it from the weights, resume
starts from the older of the two, losing only the steps since it.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import torch
from safetensors import SafetensorError, safe_open
from safetensors.torch import load_file, save

from motioncomp import __version__
from motioncomp.diffusion.eps_model import LEGACY_PARAMETERISATION, EpsModel
from motioncomp.diffusion.policy import Policy
from motioncomp.diffusion.representation import Representation
from motioncomp.diffusion.run_config import (CONFIG_FILE, DIVERGED_FILE, FORMAT, check_config,  # noqa: F401
                                             read_config)  # re-exported
from motioncomp.diffusion.schedule import Schedule, ScheduleConfig
from motioncomp.model.dit import DiT1D, DiTConfig
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_bytes, atomic_write_json

WEIGHTS_FILE = "model.safetensors"
STATE_FILE = "train_state.pt"
LOG_FILE = "log.jsonl"


def save_weights(run_dir: Path, model: torch.nn.Module, config: dict) -> None:
    """Write the (EMA) weights and ``config.json`` atomically, weights first."""
    run_dir = Path(run_dir)
    tensors = {k: v.detach().to("cpu").contiguous() for k, v in model.state_dict().items()}
    atomic_write_bytes(run_dir / WEIGHTS_FILE, save(tensors, metadata=_metadata_header(config)))
    atomic_write_json(run_dir / CONFIG_FILE, {"format": FORMAT, "version": __version__, **config})


IDENTITY = ("model", "parameterisation", "schedule", "representation", "horizon", "dof")  # what the weights mean


def config_hash(config: dict) -> str:
    """SHA-256 of the config fields that say what the weights compute (:data:`IDENTITY`), as canonical JSON."""
    identity = {k: config.get(k) for k in IDENTITY}
    identity["parameterisation"] = identity["parameterisation"] or LEGACY_PARAMETERISATION
    return hashlib.sha256(json.dumps(identity, sort_keys=True, default=str).encode()).hexdigest()


def _weights_metadata(config: dict) -> dict:
    """What the weights file records about the config it was saved with (checked on load): step, sizes, the
    parameterisation, representation and model config, and :func:`config_hash`."""
    meta = {"step": config.get("step", 0)}
    if "horizon" in config:
        meta["horizon"] = config["horizon"]
    if "schedule" in config:
        meta["T"] = config["schedule"].get("num_train_timesteps")
    if "model" in config:
        meta["patch"] = config["model"].get("patch")
    meta["parameterisation"] = config.get("parameterisation", LEGACY_PARAMETERISATION)
    for key in ("representation", "model"):
        if key in config:
            meta[key] = json.loads(json.dumps(config[key], default=str))
    meta["config_sha256"] = config_hash(config)
    return meta


def _metadata_header(config: dict) -> dict[str, str]:
    # One key only: safetensors stores metadata in a hash map whose order varies between processes.
    return {"motioncomp": json.dumps(_weights_metadata(config), sort_keys=True)}


def save_train_state(run_dir: Path, state: dict) -> None:
    """``torch.save`` the training state to memory, then write it atomically."""
    buf = io.BytesIO()
    torch.save(state, buf)
    atomic_write_bytes(Path(run_dir) / STATE_FILE, buf.getvalue())


def load_train_state(run_dir: Path) -> dict:
    """The training state saved by :func:`save_train_state`; one-line error if missing or corrupt."""
    path = Path(run_dir) / STATE_FILE
    if not path.is_file():
        raise MotioncompError(f"nothing to resume: no {STATE_FILE} in {run_dir}")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # pickle, zip and EOF errors all mean the same thing here
        raise MotioncompError(f"corrupt training state {path}: {type(e).__name__}: {e}") from None


def _first_difference(key: str, value, stored) -> tuple[str, object, object]:
    """The dotted name and both values of the first field where ``value`` and ``stored`` differ."""
    if isinstance(value, dict) and isinstance(stored, dict):
        for k in sorted(set(value) | set(stored)):
            if value.get(k) != stored.get(k):
                return _first_difference(f"{key}.{k}", value.get(k), stored.get(k))
    return key, value, stored


def check_weights_metadata(config: dict, path: Path) -> None:
    """One-line error if what the weights file records about its config differs from ``config``: sizes,
    parameterisation, representation, model config, then the config hash. Older files record fewer of
    these (T, horizon and patch; or nothing): what they record is checked."""
    try:
        with safe_open(str(path), "pt") as f:
            stored = json.loads((f.metadata() or {}).get("motioncomp", "{}"))
    except (SafetensorError, OSError, json.JSONDecodeError):
        return  # load_state_dict reports unreadable files
    if not isinstance(stored, dict):
        raise MotioncompError(f"{path}: the weights' motioncomp metadata is not a JSON object")
    for key, value in _weights_metadata(config).items():
        if key != "step" and key in stored and stored[key] != value:
            field, now, then = _first_difference(key, value, stored[key])
            raise MotioncompError(f"{path.parent / CONFIG_FILE}: {field} is {now!r:.80} but the weights were saved "
                                  f"with {field} {then!r:.80} (weights from another run?)")


def build_model(config: dict) -> EpsModel:
    """A fresh ε-model with the sizes, schedule and parameterisation in ``config`` (legacy configs without a
    ``parameterisation`` field get :data:`~motioncomp.diffusion.eps_model.LEGACY_PARAMETERISATION`)."""
    schedule = Schedule(ScheduleConfig.from_dict(config["schedule"]))
    parameterisation = config.get("parameterisation", LEGACY_PARAMETERISATION)
    return EpsModel(DiT1D(DiTConfig.from_dict(config["model"])), schedule, parameterisation)


def load_state_dict(path: Path) -> dict[str, torch.Tensor]:
    """Tensors of a safetensors file, checked to be finite; one-line errors."""
    if not path.is_file():
        raise MotioncompError(f"no weights at {path}")
    try:
        tensors = load_file(path)
    except PermissionError:
        raise MotioncompError(f"cannot read weights file {path}: permission denied") from None
    except (SafetensorError, OSError, ValueError) as e:
        raise MotioncompError(f"corrupt weights file {path}: {e}") from None
    for name, t in tensors.items():
        if t.is_floating_point() and not torch.isfinite(t).all():
            raise MotioncompError(f"weights file {path} has NaN or inf in '{name}'")
    return tensors


def load_policy(run_dir: Path, device: str | torch.device = "cpu") -> Policy:
    """The EMA policy of a run directory, on ``device``; one-line errors for missing/corrupt/NaN files."""
    run_dir = Path(run_dir)
    config = read_config(run_dir)
    model = build_model(config)
    tensors = load_state_dict(run_dir / WEIGHTS_FILE)
    check_weights_metadata(config, run_dir / WEIGHTS_FILE)
    try:
        model.load_state_dict(tensors, strict=True)
    except RuntimeError as e:
        first = str(e).strip().splitlines()
        raise MotioncompError(f"weights in {run_dir} do not match config.json: {' '.join(first[:2])}") from None
    representation = Representation.from_dict(config["representation"])
    return Policy(model.to(device), Schedule(ScheduleConfig.from_dict(config["schedule"])), representation, config, device)
