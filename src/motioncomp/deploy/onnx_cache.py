"""The ONNX export that ``--backend auto`` evaluates: written once beside a run's weights, keyed on their hash.

:func:`cached_onnx` returns ``RUN/onnx-cache/<digest>``, where ``<digest>`` is the first 16 hex digits of the
SHA-256 of ``model.safetensors``, exporting it there on first use (atomically, so two processes that race
both end with the same directory). Retrained weights get a new digest, so a stale export is never used. A run
directory that cannot be written caches under the user cache (``$XDG_CACHE_HOME/motioncomp/onnx``) instead.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from motioncomp.deploy.onnx_export import export_onnx, is_onnx_dir
from motioncomp.diffusion.checkpoint import WEIGHTS_FILE
from motioncomp.runtime.errors import MotioncompError

CACHE_DIR = "onnx-cache"


def weights_digest(run_dir: Path) -> str:
    """The first 16 hex digits of the SHA-256 of the run's weights file (a one-line error when it is missing)."""
    path = Path(run_dir) / WEIGHTS_FILE
    try:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
        return h.hexdigest()[:16]
    except OSError as e:
        raise MotioncompError(f"cannot read {path}: {e.strerror or e}") from None


def _user_cache() -> Path:
    """Where exports go when the run directory is read-only."""
    root = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(root) / "motioncomp" / "onnx"


def cache_path(run_dir: Path) -> Path:
    """Where the run's export for its current weights lives (or will): beside the weights when that is writable."""
    run_dir, digest = Path(run_dir), weights_digest(run_dir)
    local = run_dir / CACHE_DIR / digest
    if is_onnx_dir(local) or os.access(run_dir, os.W_OK):
        return local
    return _user_cache() / digest


def cached_onnx(run_dir: Path) -> Path:
    """The ONNX export of the run at ``run_dir`` for its current weights, exported on first use."""
    out = cache_path(run_dir)
    if is_onnx_dir(out):
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        return export_onnx(run_dir, out)
    except MotioncompError:
        if is_onnx_dir(out):  # another process wrote it first
            return out
        raise
