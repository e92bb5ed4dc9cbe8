"""The report's "Training" section: every policy the study trained, its loss curves in one small figure.

The report stage (:mod:`motioncomp.study.reproduce`) hands :func:`training_section` the run directories of
the policies its experiments used (:func:`policy_runs`); the section reads each run's ``log.jsonl`` (the
numbers its TensorBoard event files hold too), draws one panel per policy with
:func:`motioncomp.viz.curves.plot_loss_curves` and tabulates each run's last logged losses. It has the
shape of an experiment's entry in ``results.json`` (title, text, tables, figures; no claims) and lives
under the results' top-level ``"training"`` key, after the experiments.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Mapping

from motioncomp.study.layout import policy_key
from motioncomp.study.scoreboard import TRAINING_KEY  # noqa: F401 (re-exported: the section's key in results.json)
from motioncomp.viz.curves import LOG_FILE, plot_loss_curves, read_log

TITLE = "Training"
FIGURE_NAME = "training_curves.png"
COLUMNS = ["policy", "steps", "last training loss", "last validation loss", "validation loss at its lowest"]
POLICY_PREFIX = policy_key("")  # the stage keys of the study's trained policies start with it


def policy_runs(stages: Mapping[str, object], keys: Iterable[str], root: Path) -> dict[str, Path]:
    """``spec -> run dir`` of the policy stages among ``keys`` (``stages``: key -> Stage, whose ``meta["spec"]``
    names the skill; else the key's folder name) that have a training log, in the order of ``keys``."""
    runs: dict[str, Path] = {}
    for key in keys:
        if not key.startswith(POLICY_PREFIX) or not (Path(root) / key / LOG_FILE).is_file():
            continue
        meta = getattr(stages.get(key), "meta", None) or {}
        runs[str(meta.get("spec", key[len(POLICY_PREFIX):]))] = Path(root) / key
    return runs


def _row(name: str, run: Path) -> list:
    log = read_log(run)
    val = [r["val_loss"] for r in log if "val_loss" in r]
    return [name, log[-1]["step"], log[-1]["loss"], val[-1] if val else None, min(val) if val else None]


def training_section(runs: Mapping[str, Path], root: Path, out_png: Path) -> dict | None:
    """The section for ``runs`` (``name -> run dir``) with its figure written to ``out_png`` (inside ``root``, the
    report's directory, to which the figure's path is relative); None when there is no run to show."""
    if not runs:
        return None
    png = plot_loss_curves(runs, out_png)
    text = (f"Each of the {len(runs)} policies the experiments above sample from, trained once and shared by them: "
            "the training loss at every logged step (line) and the validation loss on the held-out demonstrations "
            "(dots), on a log scale, from each run's log.jsonl; its TensorBoard event files (tensorboard --logdir on "
            "the run's policies/ folder) hold the same curves with the learning rate, gradient norm and samples/s.")
    table = {"title": "Policies trained", "columns": list(COLUMNS),
             "rows": [_row(name, run) for name, run in runs.items()],
             "note": "the denoising loss of the network's output per logged step (unitless); – where no validation ran"}
    return {"title": TITLE, "text": text, "tables": [table], "figures": [str(Path(png).relative_to(root))]}
