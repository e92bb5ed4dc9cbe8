"""``explore``: the interactive composition explorer in the browser."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro

from motioncomp.runtime.precision_names import PRECISION_CHOICES


def explore(
    runs: Annotated[list[Path], tyro.conf.arg(metavar="RUN_DIR"), tyro.conf.Positional],
    port: int = 8080,
    host: str = "127.0.0.1",
    device: str = "cpu",
    out: Path = Path("composed.npz"),
    threads: Optional[int] = 1,
    weights: Optional[str] = None,
    screenshot: Optional[Path] = None,
    overwrite: bool = False,
    save_dir: Path = Path("."),
    precision: Literal[PRECISION_CHOICES] = PRECISION_CHOICES[0],
    scene: Optional[Path] = None,
    obstacle: Annotated[tuple[str, ...], tyro.conf.UseAppendAction] = (),
    table: Optional[float] = None,
    goal: Optional[str] = None,
    constraint_weight: float = 1.0,
) -> None:
    """Compose policies by hand in a local web app: weight sliders, sampler, start states, the FR3 in 3-D.

    Open the printed address in a browser. Save writes the shown samples as a .npz under --save-dir
    (never outside it, an existing file only with "overwrite existing" ticked) and prints the exact
    `motioncomp compose` command that reproduces them. With --scene (or --obstacle, --table, --goal) the samples
    are composed with the constraints; each obstacle has a gizmo to drag (releasing it resamples) and a size, and
    "Save scene" writes the scene file under --save-dir. The goal (--goal, or the "add goal" button) is a green
    marker with a gizmo: releasing it re-solves the IK goal and resamples; the status counts the samples on task.

    Args:
        runs: One or more run directories written by `motioncomp train`.
        port: Port to serve on (an error if it is in use).
        host: Address to bind; the default serves this machine only (any other prints a warning: whoever reaches
            it can compose and Save).
        device: Torch device for sampling (cpu, cuda, mps).
        out: Default file name in the Save box, relative to --save-dir.
        threads: Torch CPU threads for sampling (one request is small; more threads only help on an idle many-core machine).
        weights: The weight sliders' start, comma-separated, one per run (default: 1 each), e.g. 0.5,0.5.
        screenshot: Instead of serving, write a PNG of the page in headless Chromium (Playwright) and exit (the README's
            docs/explore.png); with --scene etc. the page composes with and draws the constraints.
        overwrite: Replace an existing --screenshot PNG.
        save_dir: The only directory Save writes into (an existing one).
        precision: Network precision: auto (bf16 only where it is native and faster, else fp32), fp32 or bf16.
        scene: Scene file (docs/scenes.md): compose with its obstacles and table as constraints (docs/constraints.md).
        obstacle: An obstacle sphere:X,Y,Z,R or box:X,Y,Z,HX,HY,HZ (m, FR3 base frame; repeatable; adds to --scene).
        table: Height (m) of a table plane the arm must stay above (replaces the scene's).
        goal: End-effector goal x,y,z (m), x,y,z,roll,pitch,yaw (rad) or x,y,z,qw,qx,qy,qz: solved by IK and
            pinned (as compose's --goal); its marker can be dragged.
        constraint_weight: Weight (>= 0) of every constraint in the composition.
    """
    from motioncomp.commands.scenes import constraint_request
    from motioncomp.runtime.values import parse_numbers

    w = None if weights is None else parse_numbers(weights, ",", "--weights")
    constraints = constraint_request(scene, obstacle, table, goal, constraint_weight)
    if screenshot is not None:
        from motioncomp.commands.outputs import hold_outputs
        from motioncomp.explore.screenshot import check_screenshot, explore_screenshot

        hold_outputs([("--screenshot", screenshot)], lambda: check_screenshot(runs, screenshot, w, overwrite))
        explore_screenshot(runs, screenshot, weights=w, device=device, threads=threads, overwrite=overwrite,
                           constraints=constraints)
        print(f"wrote {screenshot}")
        return
    from motioncomp.explore.server import serve

    serve(runs, host=host, port=port, device=device, out=out, threads=threads, weights=w, save_dir=save_dir,
          precision=precision, constraints=constraints)


COMMANDS = {"explore": explore}
