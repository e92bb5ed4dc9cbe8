"""CLI commands for demonstrations: ``generate`` and ``plot``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import tyro

from motioncomp.data.defaults import DEFAULT_DT, DEFAULT_HORIZON


def generate(
    primitive: str,
    out: Path,
    n: int | None = None,
    seed: int = 0,
    q0: Path | None = None,
    dt: float = DEFAULT_DT,
    horizon: int = DEFAULT_HORIZON,
    workers: int = 1,
    progress: bool = True,
    overwrite: bool = False,
) -> None:
    """Generate FR3 demonstrations of a primitive spec with differential IK.

    SPEC examples: reach+x, circle-yz@-z, shake+y, oscillate-z, mixtures reach+x|reach+y
    (weights reach+x:2|reach+y:1), superpositions reach+x&circle-yz (scales reach+x*0.75&circle-yz*0.25).
    OUT is a dataset dir (episodes.npz + meta.json) or a .npz file.

    Args:
        primitive: The primitive spec.
        out: Output dataset directory (or .npz file).
        n: Number of demonstrations (default 250, or one per row of --q0).
        seed: Random seed; the same seed gives identical arrays.
        q0: Initial joint states to start from: a (n, 7) .npy file, or a trajectory set whose q[:, 0] is used.
        dt: Control period in seconds.
        horizon: Number of control steps L (the demonstrations have L+1 states).
        workers: Worker processes (the output does not depend on it).
        progress: Show a progress bar.
        overwrite: Replace an existing dataset (or trajectory file) at OUT.
    """
    from motioncomp.commands.checks import check_generate
    from motioncomp.commands.outputs import hold_outputs

    hold_outputs([("--out", out)], lambda: check_generate(out, n, seed, dt, horizon, workers, overwrite, q0))
    from motioncomp.data.generate import generate_demonstrations, load_initial_states
    from motioncomp.trajectories import save_trajectories

    init = None if q0 is None else load_initial_states(q0)
    if n is None and init is None:
        n = 250
    ts = generate_demonstrations(primitive, n, seed=seed, q0=init, dt=dt, horizon=horizon,
                                 progress=progress, workers=workers)
    save_trajectories(out, ts)
    err, rej = ts.meta["tracking_error_m"], ts.meta["rejections"]
    why = ", ".join(f"{k} {v}" for k, v in rej["per_reason"].items() if v)
    print(f"wrote {len(ts)} demonstrations of {ts.meta['spec']} to {out} (tracking error max "
          f"{err['max'] * 1e3:.2f} mm, p95 {err['p95'] * 1e3:.2f} mm; {rej['count']} rejected, {rej['rate']:.1%}"
          f"{': ' + why if why else ''}); {ts.meta['singular_band']['redrawn']} redrawn for entering the IK's "
          f"singularity-damping band (sigma < {ts.meta['singular_band']['threshold']:g})")


def plot(
    path: tyro.conf.Positional[Path],
    out: Path,
    title: str | None = None,
    max_paths: int | None = None,
    overwrite: bool = False,
    scene: Optional[Path] = None,
    obstacle: Annotated[tuple[str, ...], tyro.conf.UseAppendAction] = (),
    table: Optional[float] = None,
) -> None:
    """Plot the end-effector paths of a trajectory set: 3-D view plus xy, xz and yz projections.

    Args:
        path: A dataset dir or trajectory .npz file.
        out: Output PNG file.
        title: Figure title (default: the set's spec).
        max_paths: Draw at most this many paths (>= 1).
        overwrite: Replace an existing PNG at OUT.
        scene: Scene file (docs/scenes.md) whose obstacles and table are drawn (replaces the set's own).
        obstacle: An obstacle sphere:X,Y,Z,R or box:X,Y,Z,HX,HY,HZ (m, FR3 base frame; repeatable; adds to --scene).
        table: Height (m) of a table plane (replaces the scene's).
    """
    from motioncomp.commands.checks import check_plot
    from motioncomp.commands.outputs import hold_outputs
    from motioncomp.commands.scene_flags import flags_scene

    hold_outputs([("--out", out)], lambda: check_plot(out, max_paths, overwrite, path, scene))
    drawn = flags_scene(scene, obstacle, table)
    from motioncomp.commands.workflows import warn_limits
    from motioncomp.trajectories import load_trajectories

    ts = load_trajectories(path)  # before matplotlib loads: a bad set fails fast
    warn_limits(ts, path)
    from motioncomp.viz.paths import plot_paths

    plot_paths(ts, out, title=title, max_paths=max_paths, scene=drawn)
    print(f"wrote {out}")


COMMANDS: dict = {"generate": generate, "plot": plot}
