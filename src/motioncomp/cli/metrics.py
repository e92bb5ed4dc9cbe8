"""``motioncomp evaluate``: MMD-FK between two trajectory sets."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import tyro

from motioncomp.metrics.mmd import DEFAULT_GAMMA


def evaluate(
    a: Annotated[Path, tyro.conf.Positional, tyro.conf.arg(metavar="A")],
    b: Annotated[Path, tyro.conf.Positional, tyro.conf.arg(metavar="B")],
    gamma: float = DEFAULT_GAMMA,
    bootstrap: int = 0,
    seed: int = 0,
    level: float = 0.95,
    json: Path | None = None,
    overwrite: bool = False,
) -> None:
    """Compare two trajectory sets (dataset dirs or .npz files) with MMD-FK.

    Prints the unbiased MMD-FK^2 (with a bootstrap confidence interval when --bootstrap K > 0),
    the end-effector-only and configuration-space MMDs, and the protocol: "paired" when both
    sets start from the same initial states (biased low, can be negative), else "independent".

    Args:
        a: First trajectory set (dataset dir or .npz).
        b: Second trajectory set (dataset dir or .npz).
        gamma: Kernel width in 1/m^2 (1/rad^2 for the config-space MMD).
        bootstrap: Number of bootstrap replicates for the confidence interval (0: none).
        seed: Seed of the bootstrap resampling.
        level: Confidence level of the interval.
        json: Also write the result to this JSON file.
        overwrite: Replace an existing JSON file at --json.
    """
    from motioncomp.checks import check_evaluate

    check_evaluate(json, bootstrap, seed, level, gamma, overwrite)
    from motioncomp.metrics.evaluate import format_evaluation
    from motioncomp.workflows import evaluate_files

    result = evaluate_files(a, b, json=json, gamma=gamma, bootstrap=bootstrap, seed=seed, level=level)
    print(format_evaluation(result))


COMMANDS = {"evaluate": evaluate}
