"""Training curves a user can watch: TensorBoard event files in the run directory, beside ``log.jsonl``.

Every log window of ``train`` (and of every policy ``reproduce`` trains) adds, at its step:
``loss/train`` (the window's mean loss), ``loss/val`` (when the validation loss is computed),
``lr``, ``grad_norm`` (the gradient's norm before clipping, at the window's last step) and
``samples_per_s`` (training samples per second over the window). ``tensorboard --logdir RUN``
shows them; ``--no-tensorboard`` (``train_policy(..., tensorboard=False)``) writes none. A fresh
run starts the curves again; a resumed one adds an event file that continues them. Without the
``tensorboard`` package installed training goes on with a warning.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from motioncomp.runtime.values import warn

CURVES_DIR = "tensorboard"
FLUSH_SECONDS = 10  # how stale a curve may be while training runs


class Curves:
    """The event-file writer of one run (a no-op when disabled or unavailable)."""

    def __init__(self, out: Path, enabled: bool, resume: bool, start_step: int, samples_per_step: int):
        self.writer, self.samples = None, samples_per_step
        self.last = (start_step, 0.0)  # (step, elapsed s) at the end of the previous window
        if not enabled:
            return
        directory = Path(out) / CURVES_DIR
        if not resume and directory.is_dir() and not directory.is_symlink():
            shutil.rmtree(directory)  # an earlier run's curves in a directory started again
        try:
            from torch.utils.tensorboard import SummaryWriter
        except ImportError:
            warn("the tensorboard package is not installed: no training curves (pip install tensorboard)")
            return
        self.writer = SummaryWriter(str(directory), flush_secs=FLUSH_SECONDS)

    def add(self, rec: dict, grad_norm: float) -> None:
        """Write the curves of one log record (``step``, ``loss``, ``lr``, ``elapsed_s``, optional ``val_loss``)."""
        if self.writer is None:
            return
        step, w = rec["step"], self.writer
        w.add_scalar("loss/train", rec["loss"], step)
        if "val_loss" in rec:
            w.add_scalar("loss/val", rec["val_loss"], step)
        w.add_scalar("lr", rec["lr"], step)
        w.add_scalar("grad_norm", grad_norm, step)
        seconds = rec["elapsed_s"] - self.last[1]
        if seconds > 0:
            w.add_scalar("samples_per_s", (step - self.last[0]) * self.samples / seconds, step)
        self.last = (step, rec["elapsed_s"])

    def close(self) -> None:
        """Flush and close the event file."""
        if self.writer is not None:
            self.writer.close()
            self.writer = None


def read_curves(run_dir: Path) -> dict[str, list[tuple[int, float]]]:
    """Every curve in ``run_dir``'s event files as (step, value) pairs, read with TensorBoard's own reader."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(Path(run_dir) / CURVES_DIR), size_guidance={"scalars": 0})
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}
