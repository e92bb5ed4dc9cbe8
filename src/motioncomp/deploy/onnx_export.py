"""Export a run's ε-network to ONNX: ε(x, t, q0) with the conditioning's normalisation inside the graph.

``model.onnx`` takes ``x`` (B, rows, dof) float32 in the representation's units, ``t`` (B,) int64
diffusion steps and ``q0`` (B, dof) float32 initial joint states in radians, and returns ``eps``
(B, rows, dof); B is dynamic. The graph computes the conditioning (q0 − obs_center) / obs_scale
itself. Beside it: the run's ``config.json`` (byte for byte) and ``normalisation.json`` (the
representation that maps x to joint trajectories and back, and the inputs' shapes and units).
The directory is written atomically; a run whose weights do not match its config, or an
energy-parameterised one (its ε is a gradient, which ONNX Runtime does not take), is refused first.
"""

from __future__ import annotations

from pathlib import Path

import torch

from motioncomp.diffusion.checkpoint import load_policy
from motioncomp.diffusion.policy import Policy
from motioncomp.diffusion.run_config import CONFIG_FILE
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_bytes, atomic_write_json

MODEL_FILE = "model.onnx"
NORMALISATION_FILE = "normalisation.json"
OPSET = 17
INPUTS = ("x", "t", "q0")


def is_onnx_dir(path: Path) -> bool:
    """Whether ``path`` is a directory this module wrote (it holds ``model.onnx`` and ``normalisation.json``)."""
    path = Path(path)
    return (path / MODEL_FILE).is_file() and (path / NORMALISATION_FILE).is_file()


class _Graph(torch.nn.Module):
    """ε(x, t, q0) of a policy's model, with q0's normalisation in the graph."""

    def __init__(self, policy: Policy):
        super().__init__()
        self.model = policy.model
        rep = policy.representation
        self.register_buffer("center", torch.tensor(rep.obs_center, dtype=torch.float32))
        self.scale = float(rep.obs_scale)

    def forward(self, x: torch.Tensor, t: torch.Tensor, q0: torch.Tensor) -> torch.Tensor:
        return self.model(x, t, (q0 - self.center) / self.scale)


def example_inputs(policy: Policy, batch: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Random (x, t, q0) for ``policy``: x ~ N(0, 1), t uniform over the steps, q0 near the conditioning's centre."""
    g = torch.Generator().manual_seed(seed)
    rows, dof = policy.event_shape
    x = torch.randn(batch, rows, dof, generator=g)
    t = torch.randint(0, policy.schedule.T, (batch,), generator=g)
    center = torch.tensor(policy.representation.obs_center, dtype=torch.float32)
    return x, t, center + 0.3 * torch.randn(batch, dof, generator=g)


def onnx_bytes(policy: Policy) -> bytes:
    """The ONNX model of ``policy``'s ε-network (opset :data:`OPSET`, dynamic batch)."""
    if policy.parameterisation == "energy":
        raise MotioncompError("an energy-parameterised policy cannot be exported to ONNX: its ε is a gradient "
                              "of the network, which needs autograd at run time")
    import io
    import warnings

    buf = io.BytesIO()
    batch = {0: "batch"}
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the tracer's notes on shape arithmetic, not the user's concern
        torch.onnx.export(_Graph(policy).eval(), example_inputs(policy, 2), buf, input_names=list(INPUTS),
                          output_names=["eps"], dynamic_axes={"x": batch, "t": batch, "q0": batch, "eps": batch},
                          opset_version=OPSET, dynamo=False)
    return buf.getvalue()


def normalisation(policy: Policy) -> dict:
    """What ``normalisation.json`` says: the representation, and the graph's inputs and output with their units."""
    rows, dof = policy.event_shape
    return {"representation": policy.representation.to_dict(),
            "conditioning": "cond = (q0 - obs_center) / obs_scale, computed inside the graph",
            "inputs": {"x": {"shape": ["B", rows, dof], "dtype": "float32", "units": "the representation's"},
                       "t": {"shape": ["B"], "dtype": "int64", "range": [0, policy.schedule.T - 1]},
                       "q0": {"shape": ["B", dof], "dtype": "float32", "units": "rad"}},
            "output": {"eps": {"shape": ["B", rows, dof], "dtype": "float32"}},
            "parameterisation": policy.parameterisation, "opset": OPSET}


def export_onnx(run_dir: Path, out: Path, *, overwrite: bool = False) -> Path:
    """Write the ONNX export of the run at ``run_dir`` into the directory ``out`` (atomically)."""
    from motioncomp.export.atomic_dir import write_dir_atomically

    run_dir = Path(run_dir)
    policy = load_policy(run_dir, "cpu")  # one-line errors for a missing, corrupt or mismatched run
    model = onnx_bytes(policy)
    config = (run_dir / CONFIG_FILE).read_bytes()

    def build(tmp: Path) -> None:
        atomic_write_bytes(tmp / MODEL_FILE, model)
        atomic_write_bytes(tmp / CONFIG_FILE, config)
        atomic_write_json(tmp / NORMALISATION_FILE, normalisation(policy))

    return write_dir_atomically(Path(out), build, overwrite=overwrite, replaceable=is_onnx_dir, what="an ONNX export")
