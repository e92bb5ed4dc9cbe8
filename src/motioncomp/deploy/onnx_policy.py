"""A policy whose ε-network runs in ONNX Runtime (CPU), loaded from an ONNX export directory.

:class:`OnnxPolicy` is a :class:`~motioncomp.diffusion.policy.Policy` in everything but the network:
the same schedule, representation, joint-box bounds and signature (from the export's
``config.json``), so the samplers and compositions treat it like the torch policy. It offers no
group evaluation (compositions call each ONNX expert in turn) and no energy.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from motioncomp.deploy.onnx_export import MODEL_FILE, is_onnx_dir
from motioncomp.diffusion.policy import Policy
from motioncomp.diffusion.representation import Representation
from motioncomp.diffusion.run_config import read_config
from motioncomp.diffusion.schedule import Schedule, ScheduleConfig
from motioncomp.model.dit import DiTConfig
from motioncomp.runtime.errors import MotioncompError


class _Sizes(torch.nn.Module):
    """Stands in for the torch network where :class:`Policy` reads its sizes and parameterisation."""

    def __init__(self, config: DiTConfig, parameterisation: str | None):
        super().__init__()
        self.config = config
        self.parameterisation = parameterisation


def _session(path: Path, threads: int, spinning: bool):
    try:
        import onnxruntime as ort
    except ImportError:
        raise MotioncompError("the onnxruntime backend needs onnxruntime: pip install 'motioncomp[onnx]'") from None
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    # A composition's experts take turns: an idle session's spinning threads would steal the busy one's cores.
    options.add_session_config_entry("session.intra_op.allow_spinning", "1" if spinning else "0")
    try:
        return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
    except Exception as e:  # onnxruntime raises its own exception types for unreadable models
        raise MotioncompError(f"cannot load ONNX model {path}: {type(e).__name__}: {str(e).splitlines()[0]}") from None


class OnnxPolicy(Policy):
    """ε(x, t | q0) from ``model.onnx`` in ``directory`` (written by ``motioncomp export RUN --format onnx``);
    ``spinning``: the session's threads wait busily between calls (fastest alone, not beside other sessions)."""

    def __init__(self, directory: Path, threads: int | None = None, spinning: bool = True):
        directory = Path(directory)
        if not is_onnx_dir(directory):
            raise MotioncompError(f"{directory} is not an ONNX export (write one with: motioncomp export RUN "
                                  f"--format onnx --out DIR)")
        config = read_config(directory)
        sizes = _Sizes(DiTConfig.from_dict(config["model"]), config.get("parameterisation"))
        super().__init__(sizes, Schedule(ScheduleConfig.from_dict(config["schedule"])),
                         Representation.from_dict(config["representation"]), config, "cpu")
        self.directory = directory
        self.session = _session(directory / MODEL_FILE, threads or torch.get_num_threads(), spinning)

    def eps(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """Predicted noise for x (B, L, dof) at steps t (B,) (or a scalar) given q0 ``obs`` ((B, dof) or (1, dof))."""
        if obs is None:
            raise MotioncompError("a policy needs obs = q0 (B, dof)")
        x = np.ascontiguousarray(x.detach().to("cpu", torch.float32).numpy())
        B = x.shape[0]
        t = np.asarray(torch.as_tensor(t).to("cpu").long().reshape(-1).numpy())
        q0 = np.asarray(torch.as_tensor(obs).to("cpu", torch.float32).numpy())
        if q0.ndim != 2 or q0.shape[1] != self.representation.dof:
            raise MotioncompError(f"obs must be q0 of shape (B, {self.representation.dof}), got {q0.shape}")
        (eps,) = self.session.run(None, {"x": x, "t": np.broadcast_to(t, (B,)).copy(),
                                         "q0": np.ascontiguousarray(np.broadcast_to(q0, (B, q0.shape[1])))})
        return torch.from_numpy(eps)

    def energy(self, x: torch.Tensor, t: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """Not available: an ONNX export has no energy."""
        raise MotioncompError("an ONNX policy has no energy (mala and hmc need the torch backend)")

    def batch_key(self) -> None:
        """None: ONNX experts are evaluated one by one."""
        return None

    def to(self, device: torch.device | str) -> "OnnxPolicy":
        """Only the CPU: one-line error for any other device."""
        if torch.device(device).type != "cpu":
            raise MotioncompError(f"the onnxruntime backend runs on the CPU only, not on '{device}'")
        return self

    def __repr__(self) -> str:
        return f"OnnxPolicy({str(self.directory)!r}, horizon={self.event_shape[0]})"
