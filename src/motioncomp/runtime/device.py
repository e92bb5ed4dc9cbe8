"""Device selection and seeding shared by training and sampling, and the facts of the machine a run used."""

from __future__ import annotations

import os
import platform
import random

import numpy as np
import torch

from motioncomp.runtime.errors import MotioncompError


def resolve_device(name: str = "auto") -> torch.device:
    """``auto`` picks cuda, then mps, then cpu; otherwise the named device, checked to exist."""
    if name == "auto":
        if torch.cuda.is_available():
            return torch.device("cuda")
        if getattr(torch.backends, "mps", None) is not None and torch.backends.mps.is_available():
            return torch.device("mps")
        return torch.device("cpu")
    try:
        dev = torch.device(name)
    except (RuntimeError, TypeError, ValueError) as e:
        raise MotioncompError(f"unknown device '{name}': {str(e).splitlines()[0]} (use auto, cpu, cuda, cuda:N or mps)") from None
    if dev.type == "cpu":
        return dev
    if dev.type == "cuda":
        if not torch.cuda.is_available():
            raise MotioncompError(f"device '{name}' requested but CUDA is not available (use --device auto or cpu)")
        if dev.index is not None and dev.index >= torch.cuda.device_count():
            raise MotioncompError(f"device '{name}' requested but there are {torch.cuda.device_count()} CUDA devices")
        return dev
    backend = getattr(torch.backends, dev.type, None) or getattr(torch, dev.type, None)
    available = getattr(backend, "is_available", None)
    if available is None or not available():
        raise MotioncompError(f"device '{name}' is not available on this machine (use --device auto or cpu)")
    return dev


def seed_everything(seed: int) -> None:
    """Seed Python, NumPy and torch global RNGs."""
    random.seed(seed)
    np.random.seed(seed % (2**32))  # seeds are already in [0, 2**32 - 1] (motioncomp.runtime.values.check_seed)
    torch.manual_seed(seed)


def machine_info() -> dict:
    """Processor, core count, torch version and threads, and the accelerator if any."""
    info = {
        "machine": platform.machine(),
        "processor": _cpu_name(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
    }
    if torch.cuda.is_available():
        info["gpu"] = torch.cuda.get_device_name(0)
    return info


def _cpu_name() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"
