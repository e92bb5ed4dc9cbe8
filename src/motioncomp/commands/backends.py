"""Which runtime evaluates the policies that ``sample`` and ``compose`` load: torch, or ONNX Runtime.

``torch`` loads a run directory (``motioncomp train``); ``onnxruntime`` loads an ONNX export
directory (``motioncomp export RUN --format onnx``) as an
:class:`~motioncomp.deploy.onnx_policy.OnnxPolicy`, on the CPU, in fp32.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal

from motioncomp.runtime.errors import MotioncompError

if TYPE_CHECKING:
    import torch

    from motioncomp.diffusion.policy import Policy

Backend = Literal["torch", "onnxruntime"]
BACKENDS: tuple[str, ...] = ("torch", "onnxruntime")


def backend_device(device: str, backend: str, precision: str = "fp32") -> "torch.device":
    """The device the samplers run on for ``backend``; one-line errors for what ONNX Runtime cannot do here."""
    import torch

    from motioncomp.runtime.device import resolve_device

    if backend not in BACKENDS:
        raise MotioncompError(f"unknown backend '{backend}' (valid: {', '.join(BACKENDS)})")
    if backend == "torch":
        return resolve_device(device)
    if device not in ("auto", "cpu"):
        raise MotioncompError(f"--backend onnxruntime runs on the CPU: use --device cpu or auto, not '{device}'")
    if precision != "fp32":
        raise MotioncompError(f"--backend onnxruntime runs in fp32, not '{precision}'")
    return torch.device("cpu")


def load_expert(path: Path, device: "torch.device", backend: str = "torch") -> "Policy":
    """The policy at ``path`` for ``backend``: a run's EMA policy (torch) or an ONNX export (onnxruntime)."""
    if backend == "onnxruntime":
        from motioncomp.deploy import OnnxPolicy

        return OnnxPolicy(Path(path))
    from motioncomp.diffusion.checkpoint import load_policy

    return load_policy(Path(path), device)
