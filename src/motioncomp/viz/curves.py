"""Training curves as a small figure: each policy's training and validation loss over its steps.

:func:`plot_loss_curves` draws one small panel per run directory from its ``log.jsonl`` (the numbers
the TensorBoard event files of :mod:`motioncomp.diffusion.train_curves` also hold), loss on a log scale,
and writes a PNG atomically; a report can show it beside its tables. Built on matplotlib's Agg canvas.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import Mapping

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_bytes

LOG_FILE = "log.jsonl"  # diffusion.checkpoint.LOG_FILE; viz reads the file, it does not train


def read_log(run_dir: Path) -> list[dict]:
    """The records of ``run_dir``'s training log (step, loss, lr, val_loss when computed); one-line errors."""
    path = Path(run_dir) / LOG_FILE
    if not path.is_file():
        raise MotioncompError(f"{run_dir} has no training log ({LOG_FILE})")
    records = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        try:
            rec = json.loads(line)
            records.append({"step": int(rec["step"]), "loss": float(rec["loss"]),
                            **({"val_loss": float(rec["val_loss"])} if "val_loss" in rec else {})})
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            raise MotioncompError(f"{path}: line {number} is not a log record") from None
    if not records:
        raise MotioncompError(f"{path} is empty: the run has not logged a step yet")
    return records


def plot_loss_curves(runs: Mapping[str, Path], out_png: Path, columns: int = 4, dpi: int = 100) -> Path:
    """One panel per ``name -> run directory`` (training loss, validation loss dots), written to ``out_png``."""
    if not runs:
        raise MotioncompError("no runs to plot")
    logs = {name: read_log(path) for name, path in runs.items()}
    cols = min(columns, len(logs))
    rows = math.ceil(len(logs) / cols)
    fig = Figure(figsize=(2.6 * cols, 2.0 * rows))
    FigureCanvasAgg(fig)
    for k, (name, log) in enumerate(logs.items()):
        ax = fig.add_subplot(rows, cols, k + 1)
        ax.plot([r["step"] for r in log], [r["loss"] for r in log], lw=1.2, label="train")
        val = [r for r in log if "val_loss" in r]
        if val:
            ax.plot([r["step"] for r in val], [r["val_loss"] for r in val], "o", ms=3, label="validation")
        if all(r["loss"] > 0 for r in log) and all(r["val_loss"] > 0 for r in val):
            ax.set_yscale("log")
        ax.set_title(name, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.set_xlabel("step", fontsize=8)
        if k == 0:
            ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write_bytes(Path(out_png), buf.getvalue())
    return Path(out_png)
