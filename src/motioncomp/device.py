"""Device selection and seeding shared by training and sampling."""

from __future__ import annotations

import random

import numpy as np
import torch

from motioncomp.errors import MotioncompError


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
    except RuntimeError as e:
        raise MotioncompError(f"unknown device '{name}': {e}") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise MotioncompError("device 'cuda' requested but CUDA is not available (use --device auto or cpu)")
    return dev


def seed_everything(seed: int) -> None:
    """Seed Python, NumPy and torch global RNGs."""
    random.seed(seed)
    np.random.seed(seed % (2**32))
    torch.manual_seed(seed)
