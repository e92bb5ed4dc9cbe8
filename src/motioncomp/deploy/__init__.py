"""Policies for robot-side runtimes: a run's denoising network as ONNX, and an ONNX Runtime expert for the samplers.

:func:`export_onnx` writes ``model.onnx`` (inputs ``x``, ``t``, ``q0``; dynamic batch) with the run's
``config.json`` and ``normalisation.json`` beside it; :class:`OnnxPolicy` loads such a directory and
follows the denoiser protocol, so ``sample`` and ``compose`` run their samplers on it
(``--backend onnxruntime``). onnx and onnxruntime are the ``onnx`` extra.
"""

from motioncomp.deploy.onnx_export import MODEL_FILE, NORMALISATION_FILE, export_onnx, is_onnx_dir
from motioncomp.deploy.onnx_policy import OnnxPolicy

__all__ = ["MODEL_FILE", "NORMALISATION_FILE", "OnnxPolicy", "export_onnx", "is_onnx_dir"]
