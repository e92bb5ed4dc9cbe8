"""Which runtime evaluates the policies that ``sample`` and ``compose`` load: torch, ONNX Runtime, or auto.

``torch`` loads a run directory (``motioncomp train``); ``onnxruntime`` loads an ONNX export
directory (``motioncomp export RUN --format onnx``) as an
:class:`~motioncomp.deploy.onnx_policy.OnnxPolicy`, on the CPU, in fp32. ``auto`` takes run directories
and evaluates them in ONNX Runtime where that is faster (:func:`settle_backend`: one policy, on the CPU, in
fp32, without constraints, for samplers that need no energy, with onnxruntime installed), from an export cached
beside the weights (:mod:`motioncomp.deploy.onnx_cache`); anywhere else in torch.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal, Sequence

from motioncomp.runtime.errors import MotioncompError

if TYPE_CHECKING:
    import torch

    from motioncomp.diffusion.policy import Policy

Backend = Literal["auto", "torch", "onnxruntime"]
BACKENDS: tuple[str, ...] = ("auto", "torch", "onnxruntime")


def backend_device(device: str, backend: str, precision: str = "fp32") -> "torch.device":
    """The device the samplers run on for ``backend``; one-line errors for what ONNX Runtime cannot do here."""
    import torch

    from motioncomp.runtime.device import resolve_device

    if backend not in BACKENDS:
        raise MotioncompError(f"unknown backend '{backend}' (valid: {', '.join(BACKENDS)})")
    if backend in ("torch", "auto"):
        return resolve_device(device)
    if device not in ("auto", "cpu"):
        raise MotioncompError(f"--backend onnxruntime runs on the CPU: use --device cpu or auto, not '{device}'")
    if precision not in ("fp32", "auto"):
        raise MotioncompError(f"--backend onnxruntime runs in fp32, not '{precision}'")
    return torch.device("cpu")


def load_expert(path: Path, device: "torch.device", backend: str = "torch", alone: bool = True) -> "Policy":
    """The policy at ``path`` for ``backend``: a run's EMA policy (torch; auto), or an ONNX export (onnxruntime;
    auto given an export directory), whose threads spin between calls only when ``alone``, not while a
    composition's other experts run."""
    from motioncomp.deploy.onnx_export import is_onnx_dir

    if backend == "onnxruntime" or (backend == "auto" and is_onnx_dir(Path(path))):
        from motioncomp.deploy import OnnxPolicy

        return OnnxPolicy(Path(path), spinning=alone)
    from motioncomp.diffusion.checkpoint import load_policy

    return load_policy(Path(path), device)


def _onnx_wins(experts: Sequence["Policy"], device: "torch.device", precision: str, sampler: str,
               constrained: bool) -> bool:
    """Whether ``auto`` evaluates ``experts`` in ONNX Runtime: one policy (torch evaluates a composition's
    experts stacked in one call, which ONNX Runtime cannot), on the CPU, fp32 or auto precision, no constraints
    (the guidance needs torch's gradients), a sampler without energies, onnx and onnxruntime importable, and a
    policy that is not energy-parameterised."""
    import importlib.util

    from motioncomp.sampling.registry import SAMPLERS

    entry = SAMPLERS.get(sampler)
    if len(experts) != 1 or device.type != "cpu" or precision not in ("fp32", "auto") or constrained \
            or entry is None or entry.needs_energy or experts[0].parameterisation == "energy":
        return False
    return importlib.util.find_spec("onnxruntime") is not None and importlib.util.find_spec("onnx") is not None


def settle_backend(backend: str, experts: Sequence["Policy"], runs: Sequence[Path], device: "torch.device",
                   precision: str = "fp32", sampler: str = "ddpm",
                   constrained: bool = False) -> tuple[str, list["Policy"], str]:
    """The backend that evaluates the loaded ``experts`` (of ``runs``, by :func:`load_expert`), the experts it
    evaluates and their precision. ``auto`` swaps a run for its cached export
    (:func:`~motioncomp.deploy.onnx_cache.cached_onnx`) where :func:`_onnx_wins`; call this after every check
    of the request, so a refused one exports nothing. torch resolves ``precision``
    (:func:`~motioncomp.runtime.precision.resolve_precision`); ONNX Runtime runs in fp32."""
    from motioncomp.deploy import OnnxPolicy
    from motioncomp.runtime.precision import resolve_precision

    experts = list(experts)
    if backend == "onnxruntime" or all(isinstance(e, OnnxPolicy) for e in experts):
        return "onnxruntime", experts, "fp32"
    if backend == "auto" and _onnx_wins(experts, device, precision, sampler, constrained):
        from motioncomp.deploy.onnx_cache import cached_onnx

        return "onnxruntime", [OnnxPolicy(cached_onnx(Path(r))) for r in runs], "fp32"
    return "torch", experts, resolve_precision(precision, device)
