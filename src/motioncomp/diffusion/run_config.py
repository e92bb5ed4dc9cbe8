"""A run directory's ``config.json``: read and checked without importing torch, so bad runs fail fast."""

from __future__ import annotations

from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import read_json
from motioncomp.runtime.resources import check_memory

CONFIG_FILE = "config.json"
FORMAT = "motioncomp-policy/1"
CONFIG_LIMIT = 4 << 20  # bytes: a config is a few kB
DIVERGED_FILE = "diverged.json"  # written by a training that diverged: its run is never sampled


def read_config(run_dir: Path) -> dict:
    """``config.json`` of a run, checked to be a motioncomp policy."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise MotioncompError(f"no run directory at {run_dir}")
    config = read_json(run_dir / CONFIG_FILE, CONFIG_LIMIT, "run config")
    if (run_dir / DIVERGED_FILE).exists():
        raise MotioncompError(f"{run_dir}: {diverged_reason(run_dir)}; its weights are not used (train it again "
                              "with a lower --lr and --overwrite)")
    if not isinstance(config, dict) or config.get("format") != FORMAT:
        raise MotioncompError(f"{run_dir / CONFIG_FILE} is not a motioncomp policy config (format {FORMAT})")
    for key in ("model", "schedule", "representation"):
        if not isinstance(config.get(key), dict):
            raise MotioncompError(f"{run_dir / CONFIG_FILE} lacks '{key}' (or it is not an object)")
    check_config(config, run_dir / CONFIG_FILE)
    return config


def diverged_reason(run_dir: Path) -> str:
    """The message a diverged training of ``run_dir`` recorded in its ``diverged.json``."""
    try:
        record = read_json(Path(run_dir) / DIVERGED_FILE, CONFIG_LIMIT, "divergence record")
        return str(record["reason"]) if isinstance(record, dict) and "reason" in record else "training diverged"
    except MotioncompError:
        return "training diverged (its divergence record is unreadable)"


def interrupted_note(config: dict, run_dir: Path) -> str | None:
    """'run R stopped at step S of N ...' when the run's training ended before its ``--steps`` (interrupted), else
    None (a finished run, or a config without the training's steps)."""
    step, train = config.get("step"), config.get("train")
    steps = train.get("steps") if isinstance(train, dict) else None
    if type(step) is int and type(steps) is int and step < steps:
        return (f"{run_dir}: its training was interrupted at step {step} of {steps}; sampling these weights "
                "(train --resume finishes it)")
    return None


def _field(config: dict, path: str):
    value = config
    for part in path.split("."):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value


def _trajectory_horizon(config: dict, where: Path) -> int:
    """The trajectories' L: the model's rows for delta_q; for a basis representation its own ``horizon``,
    whose ``coeffs`` must be the model's rows."""
    rep, rows = config["representation"], config["model"]["horizon"]
    if rep.get("kind", "delta_q") == "delta_q":
        return rows
    if rep.get("coeffs") != rows:
        raise MotioncompError(f"{where}: model.horizon = {rows} rows disagrees with representation.coeffs = "
                              f"{rep.get('coeffs')}")
    return rep.get("horizon")


def check_config(config: dict, where: Path) -> None:
    """One-line error naming the field unless the config's sizes are positive integers that agree with each other."""
    model = config["model"]
    for key in ("horizon", "dof", "cond_dim", "patch", "hidden", "depth", "heads"):
        v = model.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
            raise MotioncompError(f"{where}: model.{key} must be a positive integer, got {v!r}")
    ratio = model.get("mlp_ratio", 4.0)
    if isinstance(ratio, bool) or not isinstance(ratio, (int, float)) or not 0 < ratio < 1e6:
        raise MotioncompError(f"{where}: model.mlp_ratio must be a positive number, got {ratio!r}")
    # the DiT's weights: about depth x (4 + 2 x mlp_ratio + 6) x hidden^2 float32 values (attention, MLP, adaLN)
    check_memory(4.0 * model["depth"] * (10 + 2 * ratio) * model["hidden"] ** 2, f"the model in {where}")
    if model["horizon"] % model["patch"]:
        raise MotioncompError(f"{where}: model.patch {model['patch']} does not divide model.horizon {model['horizon']}")
    T = config["schedule"].get("num_train_timesteps")
    if isinstance(T, bool) or not isinstance(T, int) or T <= 0:
        raise MotioncompError(f"{where}: schedule.num_train_timesteps must be a positive integer, got {T!r}")
    L = _trajectory_horizon(config, where)
    agree = (("horizon", L), ("dof", model["dof"]), ("dataset.meta.L", L), ("train.schedule", config["schedule"]))
    for path, expected in agree:
        stored = _field(config, path)
        if stored is not None and stored != expected:
            raise MotioncompError(f"{where}: {path} = {stored} disagrees with the model's {expected}")
    centre = _field(config, "representation.obs_center")
    if isinstance(centre, list) and len(centre) != model["dof"]:
        raise MotioncompError(f"{where}: representation.obs_center has {len(centre)} joints, model.dof is {model['dof']}")
