"""The ``fewshot`` figure of MMD-FK against k: one line per method, its draws' range as a band."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from motioncomp.runtime.files import atomic_write_bytes
from motioncomp.study.experiments.fewshot_measure import FITTED, METHODS


def curve_plot(out_png: Path, curve: dict[str, dict], floor: dict, title: str) -> Path:
    """Per fitted method: the draw mean with its paired interval against k, the draws' range shaded; the floor dotted."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ks = sorted(int(k) for k in curve)
    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    for i, m in enumerate(FITTED):
        vals = [curve[str(k)][m] for k in ks]
        v = np.array([e["value"] for e in vals])
        err = np.array([[e["value"] - e["low"], e["high"] - e["value"]] for e in vals]).T
        ax.errorbar(ks, v, yerr=np.maximum(err, 0), marker="o", ms=4, capsize=3, color=f"C{i}", label=METHODS[m])
        ax.fill_between(ks, [e["spread"][0] for e in vals], [e["spread"][1] for e in vals], color=f"C{i}", alpha=0.15)
    ax.axhline(floor["value"], ls=":", color="k", lw=1, label="noise floor")
    ax.set_xscale("log")
    ax.set_xticks(ks, [str(k) for k in ks])
    ax.minorticks_off()
    ax.set_xlabel("k (demonstrations)")
    ax.set_ylabel("MMD-FK (paired, held out)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    atomic_write_bytes(Path(out_png), buf.getvalue())
    return Path(out_png)
