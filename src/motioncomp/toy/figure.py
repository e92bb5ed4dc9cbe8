"""The 2-D toy's figure: a scatter of each expert's samples, then one panel per weighting."""

from __future__ import annotations

from typing import Sequence

import numpy as np


def weight_key(w: Sequence[float]) -> str:
    """``w_2_1`` for weights (2, 1); used as the array name in samples.npz."""
    return "w_" + "_".join(f"{v:g}".replace("-", "m").replace(".", "p") for v in w)


def render_figure(samples: dict[str, np.ndarray], result: dict) -> bytes:
    """PNG bytes of a Fig.-2-like row: expert 1, expert 2, then one panel per weighting (exact mean marked)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("expert 1", samples["expert_1"], None), ("expert 2", samples["expert_2"], None)]
    for row in result["weightings"]:
        w = row["weights"]
        panels.append((f"w = ({w[0]:g}, {w[1]:g})", samples[weight_key(w)], row["exact_mean"]))
    fig, axes = plt.subplots(1, len(panels), figsize=(2.6 * len(panels), 2.8), squeeze=False)
    lim = 5 + 3.5 * max(result["stds"])
    for ax, (title, x, exact) in zip(axes[0], panels):
        ax.scatter(x[:, 0], x[:, 1], s=2, alpha=0.35, color="tab:blue" if exact is None else "tab:purple")
        if exact is not None:
            ax.plot(*exact, marker="x", color="k", markersize=8, label="exact mean")
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), title=title, aspect="equal")
        ax.tick_params(labelsize=7)
    kind = "analytic" if result["analytic"] else "learned"
    fig.suptitle(f"2-D toy: {kind} experts, {result['mode']} mode, {result['sampler']} sampler", fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()
