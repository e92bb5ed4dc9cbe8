"""Figures of the study: end-effector path panels (via ``viz.paths``) and MMD-FK against the blend weight."""

from __future__ import annotations

import io
import textwrap
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from motioncomp.runtime.files import atomic_write_bytes
from motioncomp.trajectories import TrajectorySet


def path_panels(out_png: Path, sets: Sequence[tuple[str, TrajectorySet]], title: str, max_paths: int,
                dpi: int = 80) -> Path:
    """One column per (name, set): the 3-D end-effector paths above the xy, xz and yz projections.

    All panels share one set of axis limits, so individual and composed policies compare directly.
    """
    from motioncomp.viz.paths import draw_paths, path_limits

    limits = path_limits([ts.ee_paths()[:max_paths] for _, ts in sets])
    # A fixed layout: constrained layout costs as much as drawing for this many axes.
    fig = Figure(figsize=(3.1 * len(sets), 11.5))
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(4, len(sets), height_ratios=(1.3, 1, 1, 1), left=0.5 / len(sets), right=0.99,
                            bottom=0.05, top=0.92, wspace=0.45, hspace=0.3)
    for col, (name, ts) in enumerate(sets):
        axes = [fig.add_subplot(grid[0, col], projection="3d")] + [fig.add_subplot(grid[r, col]) for r in (1, 2, 3)]
        draw_paths(axes, ts, limits, max_paths)
        axes[0].set_title(textwrap.fill(name, 28) + f"\n(n={len(ts)})", fontsize=9)  # long specs overflow the panel
        for ax in axes[1:]:
            ax.tick_params(labelsize=7)
    fig.suptitle(title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write_bytes(Path(out_png), buf.getvalue())
    return Path(out_png)


def mmd_vs_weight(out_png: Path, weights: Sequence[float], series: dict[str, dict[str, list[dict]]],
                  floors: dict[str, list[dict]], title: str) -> Path:
    """MMD-FK (with bootstrap CIs) against w, one panel per sampler.

    ``series[sampler][target]`` is a list over ``weights`` of MMD dicts; ``floors[target]`` the
    matching paired noise floors (drawn as a dotted line of the target's colour) or omitted.
    """
    fig = Figure(figsize=(5.2 * len(series), 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(series), squeeze=False)[0]
    w = np.asarray(weights, dtype=np.float64)
    for ax, (sampler, targets) in zip(axes, series.items()):
        for i, (target, vals) in enumerate(targets.items()):
            colour = f"C{i}"
            v = np.array([m["value"] for m in vals])
            err = np.array([[m["value"] - m["low"], m["high"] - m["value"]] for m in vals]).T
            ax.errorbar(w, v, yerr=np.maximum(err, 0), marker="o", ms=4, capsize=3, color=colour, label=target)
            if target in floors:
                ax.plot(w, [m["value"] for m in floors[target]], ":", color=colour, lw=1)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("w (weight of reach+x)")
        ax.set_ylabel("MMD-FK (paired)")
        ax.set_title(sampler)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title + " (dotted: paired noise floors)")
    return _save(fig, out_png)


def _save(fig: Figure, out_png: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    atomic_write_bytes(Path(out_png), buf.getvalue())
    return Path(out_png)


def ratio_bars(out_png: Path, labels: Sequence[str], series: dict[str, Sequence[float | None]],
               targets: dict[str, float], title: str) -> Path:
    """Horizontal bars of each series (one panel per series; log scale where it spans a decade) per label, the target
    as a dashed line; bars past their target are red."""
    fig = Figure(figsize=(4.2 * len(series) + 3.0, 0.22 * len(labels) + 1.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(series), squeeze=False, sharey=True)[0]
    y = np.arange(len(labels))
    for ax, (name, values) in zip(axes, series.items()):
        v = np.array([np.nan if x is None else x for x in values], dtype=np.float64)
        ok = v <= targets.get(name, np.inf)
        ax.barh(y, v, color=np.where(ok, "tab:green", "tab:red"))
        if name in targets:
            ax.axvline(targets[name], ls="--", color="k", lw=1)
        finite = v[np.isfinite(v) & (v > 0)]
        if finite.size and finite.max() > 10 * finite.min():  # a log axis only where the ratios span a decade
            ax.set_xscale("log")
        ax.set_title(name)
        ax.grid(alpha=0.3, axis="x")
    axes[0].set_yticks(y, labels, fontsize=7)
    axes[0].invert_yaxis()
    fig.suptitle(title, fontsize=9)
    return _save(fig, out_png)
