"""``motioncomp evaluate``: MMD-FK, smoothness and end-point error of two trajectory sets."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import tyro

from motioncomp.metrics.mmd import DEFAULT_GAMMA, SHARP_GAMMA


def evaluate(
    a: Annotated[Path, tyro.conf.Positional, tyro.conf.arg(metavar="A")],
    b: Annotated[Path, tyro.conf.Positional, tyro.conf.arg(metavar="B")],
    gamma: float = DEFAULT_GAMMA,
    bootstrap: int = 0,
    seed: int = 0,
    level: float = 0.95,
    sharp_gamma: float = SHARP_GAMMA,
    duration_paths: int = 20,
    json: Path | None = None,
    overwrite: bool = False,
    scene: Optional[Path] = None,
    obstacle: Annotated[tuple[str, ...], tyro.conf.UseAppendAction] = (),
    table: Optional[float] = None,
) -> None:
    """Compare two trajectory sets (dataset dirs or .npz files): MMD-FK, smoothness, limits, end points.

    Prints the unbiased MMD-FK^2 at --gamma and at the sharp --sharp-gamma (which resolves
    centimetre differences between nearby paths), with bootstrap confidence intervals when
    the option --bootstrap K > 0, the end-effector-only and
    configuration-space MMDs, and the protocol: "paired" when both sets start from the same
    initial states (biased low, can be negative), else "independent". Then, for each set: the
    jerk, mean of |d^3 q| per step over steps and joints (mrad/step^3), the time-optimal
    duration under the FR3's velocity and acceleration limits (toppra; the median over the
    first N = --duration-paths paths), trajectories outside the joint ranges, and for a pure
    reach spec the end point's off-axis error; and A/B ratios (jerk: means, duration:
    medians), e.g. samples against the ground truth as B.

    Args:
        a: First trajectory set (dataset dir or .npz).
        b: Second trajectory set (dataset dir or .npz).
        gamma: Kernel width in 1/m^2 (1/rad^2 for the config-space MMD).
        bootstrap: Number of bootstrap replicates for the confidence interval (0: none).
        seed: Seed of the bootstrap resampling.
        level: Confidence level of the interval.
        sharp_gamma: Kernel width in 1/m^2 of the sharp MMD-FK.
        duration_paths: Time the first N paths of each set (about 40 ms of CPU each); 0 skips durations.
        json: Also write the result to this JSON file.
        overwrite: Replace an existing JSON file at --json.
        scene: Scene file (docs/scenes.md) to measure both sets' collisions and clearances in (replaces a set's own).
        obstacle: An obstacle sphere:X,Y,Z,R or box:X,Y,Z,HX,HY,HZ (m, FR3 base frame; repeatable; adds to --scene).
        table: Height (m) of a table plane (replaces the scene's).
    """
    from motioncomp.commands.checks import check_evaluate
    from motioncomp.commands.outputs import hold_outputs
    from motioncomp.commands.scene_flags import evaluate_in_scene, flags_scene, format_result

    hold_outputs([("--json", json)],
                 lambda: check_evaluate(json, bootstrap, seed, level, gamma, overwrite, (a, b), scene))
    result = evaluate_in_scene(a, b, flags_scene(scene, obstacle, table), json=json, gamma=gamma, bootstrap=bootstrap,
                               seed=seed, level=level, sharp_gamma=sharp_gamma, duration_paths=duration_paths)
    print(format_result(result))


COMMANDS = {"evaluate": evaluate}
