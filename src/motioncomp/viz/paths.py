"""End-effector path plots: a 3-D view and the xy, xz, yz projections of trajectory sets.

``plot_paths`` draws one row per set (3-D view plus three projections), all rows on the same
axis limits with equal aspect, so panels of individual and composed policies compare directly.
``draw_paths`` fills four given axes and is the building block for custom layouts. A set whose meta
records a scene (``sample``/``compose`` with constraints) gets its obstacles and table drawn too
(:mod:`motioncomp.viz.obstacles`). Figures are
built on matplotlib's Agg canvas (no display, no pyplot state).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_bytes
from motioncomp.scene.shapes import Scene
from motioncomp.trajectories import TrajectorySet
from motioncomp.viz.obstacles import draw_scene, scene_of

PROJECTIONS = (("x", "y"), ("x", "z"), ("y", "z"))
_AXIS = {"x": 0, "y": 1, "z": 2}


def path_limits(paths: Sequence[np.ndarray], pad: float = 0.02) -> np.ndarray:
    """A cube (3, 2) of equal side lengths that holds every path, padded by ``pad`` metres."""
    pts = np.concatenate([p.reshape(-1, 3) for p in paths])
    lo, hi = pts.min(0), pts.max(0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2 + pad
    return np.stack([centre - half, centre + half], axis=1)


def _colours(labels: np.ndarray | None, n: int) -> tuple[list, np.ndarray]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    idx = np.zeros(n, dtype=int) if labels is None else np.asarray(labels).astype(int)
    return [cmap(i % 10) for i in range(idx.max() + 1)], idx


def draw_paths(
    axes: Sequence, ts: TrajectorySet, limits: np.ndarray | None = None, max_paths: int | None = None,
    linewidth: float = 0.8, alpha: float = 0.6, scene: Scene | None = None,
) -> None:
    """Draw ``ts``'s paths into ``axes`` = (3-D axes, xy, xz, yz), coloured by label, starts marked, and the
    obstacles of ``scene``, by default the scene its meta records."""
    paths = ts.ee_paths()
    labels = ts.label
    if max_paths is not None and len(paths) > max_paths:
        paths = paths[:max_paths]
        labels = None if labels is None else labels[:max_paths]
    limits = path_limits([paths]) if limits is None else limits
    colours, idx = _colours(labels, len(paths))
    names = ts.meta.get("label_names") or []
    ax3d, *ax2d = axes
    scene = scene_of(ts.meta) if scene is None else scene
    if scene is not None:
        draw_scene(axes, scene, limits)
    for p, c in zip(paths, idx):
        ax3d.plot(p[:, 0], p[:, 1], p[:, 2], color=colours[c], lw=linewidth, alpha=alpha)
        for ax, (a, b) in zip(ax2d, PROJECTIONS):
            ax.plot(p[:, _AXIS[a]], p[:, _AXIS[b]], color=colours[c], lw=linewidth, alpha=alpha)
    starts = paths[:, 0]
    ax3d.scatter(starts[:, 0], starts[:, 1], starts[:, 2], color="k", s=6, depthshade=False)
    for ax, (a, b) in zip(ax2d, PROJECTIONS):
        ax.scatter(starts[:, _AXIS[a]], starts[:, _AXIS[b]], color="k", s=6, zorder=3)
        ax.set_xlim(*limits[_AXIS[a]])
        ax.set_ylim(*limits[_AXIS[b]])
        ax.set_aspect("equal")
        ax.set_xlabel(f"{a} [m]")
        ax.set_ylabel(f"{b} [m]")
        ax.grid(alpha=0.3)
    for i, lim in enumerate(limits):
        getattr(ax3d, f"set_{'xyz'[i]}lim")(*lim)
    ax3d.set_box_aspect((1, 1, 1), zoom=0.85)
    for a in "xyz":
        getattr(ax3d, f"set_{a}label")(f"{a} [m]", labelpad=2)
    ax3d.tick_params(labelsize=7)
    present = sorted(set(idx.tolist())) if labels is not None else []
    if len(present) > 1 or (present and names):
        from matplotlib.lines import Line2D

        handles = [Line2D([], [], color=colours[i], label=names[i] if i < len(names) else f"label {i}")
                   for i in present]
        ax2d[-1].legend(handles=handles, loc="best", fontsize=7, framealpha=0.8)


def plot_paths(
    sets: TrajectorySet | Sequence[TrajectorySet], out_png: Path, title: str | None = None,
    names: Sequence[str] | None = None, max_paths: int | None = None, dpi: int = 110, scene: Scene | None = None,
) -> Path:
    """Plot one row (3-D + xy, xz, yz) per trajectory set on shared limits; write ``out_png`` atomically.
    ``scene``: the obstacles and table drawn in every row, in place of those each set records."""
    sets = [sets] if isinstance(sets, TrajectorySet) else list(sets)
    if not sets:
        raise MotioncompError("plot_paths needs at least one trajectory set")
    if max_paths is not None and max_paths < 1:
        raise MotioncompError(f"max_paths must be at least 1, got {max_paths}")
    if any(len(ts) == 0 for ts in sets):
        raise MotioncompError("cannot plot a trajectory set with no trajectories")
    if names is not None and len(names) != len(sets):
        raise MotioncompError(f"got {len(names)} names for {len(sets)} trajectory sets")
    limits = path_limits([ts.ee_paths()[:max_paths] for ts in sets])
    fig = Figure(figsize=(17, 4.3 * len(sets)), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(len(sets), 4, width_ratios=(1.2, 1, 1, 1))
    for row, ts in enumerate(sets):
        axes = [fig.add_subplot(grid[row, 0], projection="3d")]
        axes += [fig.add_subplot(grid[row, k]) for k in (1, 2, 3)]
        draw_paths(axes, ts, limits, max_paths, scene=scene)
        row_name = names[row] if names is not None else ts.meta.get("spec")
        if row_name:
            axes[0].set_title(f"{row_name} (n={len(ts)})", fontsize=10)
    if title:
        fig.suptitle(title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    out_png = Path(out_png)
    atomic_write_bytes(out_png, buf.getvalue())
    return out_png
