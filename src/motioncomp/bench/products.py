"""Sampler accuracy on analytic products of Gaussians: error of the mean and variance against ε-evaluations.

Two products with closed forms (:func:`~motioncomp.toy.analytic.gaussian_product`):

- ``2d``: N((5,5), I) · N((-5,-5), 4I) = N((3,3), 0.8 I), the product every sampler's defaults
  were chosen on;
- ``3d``: two correlated Gaussians with unequal covariances (:data:`PRODUCTS`).

Errors: ``mean_err`` = ‖m̂ − m‖ / ‖m‖, ``var_err`` = the mean over dimensions of |Ĉ_ii / C_ii − 1|.
``python -m motioncomp.bench.products OUT_DIR`` writes ``products.json`` and ``samplers_error.png``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import torch

from motioncomp.runtime.files import atomic_write_bytes, atomic_write_json
from motioncomp.sampling.registry import SAMPLERS

S1_3D = ((1.0, 0.6, 0.0), (0.6, 2.0, 0.3), (0.0, 0.3, 0.5))
S2_3D = ((3.0, -1.0, 0.5), (-1.0, 1.5, 0.0), (0.5, 0.0, 2.0))
PRODUCTS = {
    "2d": (((5.0, 5.0), (-5.0, -5.0)), (1.0, 4.0), (1.0, 1.0)),
    "3d": (((4.0, 1.0, -2.0), (-3.0, 3.0, 2.0)), (S1_3D, S2_3D), (1.0, 1.0)),
}

# (label, sampler, options) swept by :func:`bench_products`; evaluations per sample follow from the options.
CONFIGS = [
    ("ddpm", "ddpm", {}),
    *[(f"ula K={k} levels 0-{hi}", "ula", {"mcmc_steps": k, "levels": (0, hi)}) for k, hi in
      [(2, 24), (4, 24), (8, 24), (10, 49), (20, 49)]],
    *[(f"uhmc K={k} L={lf} levels 0-{hi}", "uhmc", {"mcmc_steps": k, "leapfrog": lf, "levels": (0, hi)})
      for k, lf, hi in [(1, 2, 24), (1, 4, 24), (2, 4, 24), (4, 4, 24), (4, 4, 49)]],
    *[(f"smc K={k} L=2 levels 0-{hi}", "smc", {"mcmc_steps": k, "levels": (0, hi)}) for k, hi in
      [(0, 24), (1, 24), (2, 24), (4, 24), (4, 49)]],
    *[(f"mala K={k} levels 0-24", "mala", {"mcmc_steps": k}) for k in (2, 4, 8)],
    *[(f"hmc K={k} L=2 levels 0-24", "hmc", {"mcmc_steps": k}) for k in (1, 2, 4)],
]
# A few configurations per sampler, for ``motioncomp bench --quick``.
QUICK_CONFIGS = [c for c in CONFIGS if c[0] in ("ddpm", "ula K=10 levels 0-49", "uhmc K=2 L=4 levels 0-24",
                                                 "smc K=2 L=2 levels 0-24", "mala K=4 levels 0-24",
                                                 "hmc K=2 L=2 levels 0-24")]
ENERGY_SAMPLERS = ("mala", "hmc")  # these get the products' energy-parameterised experts (toy/energy.py)


def product_target(name: str, energy: bool = False):
    """(composition of the product's analytic experts, exact mean, exact covariance) of product ``name``;
    ``energy``: experts that also give their energy (for mala / hmc)."""
    from motioncomp.sampling.composition import Composition
    from motioncomp.toy.analytic import GaussianMixtureDenoiser, gaussian_product
    from motioncomp.toy.energy import GaussianMixtureEnergy

    means, covs, weights = PRODUCTS[name]
    covs = [np.asarray(c, dtype=np.float64) for c in covs]
    cls = GaussianMixtureEnergy if energy else GaussianMixtureDenoiser
    experts = [cls.gaussian(m, c) for m, c in zip(means, covs)]
    mean, cov = gaussian_product(means, covs, weights)
    return Composition(experts, weights, "product"), mean, cov


def product_errors(x: np.ndarray, mean: np.ndarray, cov: np.ndarray) -> dict:
    """``mean_err`` (relative norm of the mean's error) and ``var_err`` (mean relative variance error) of samples x."""
    x = np.asarray(x, dtype=np.float64)
    var = x.var(0, ddof=1)
    return {"mean_err": float(np.linalg.norm(x.mean(0) - mean) / np.linalg.norm(mean)),
            "var_err": float(np.mean(np.abs(var / np.diag(cov) - 1.0)))}


def measure(product: str, sampler: str, n: int, seed: int, **options) -> dict:
    """Sample ``n`` points of ``product`` with ``sampler``; errors, ε-evaluations per sample and the sampler's stats."""
    from motioncomp.sampling.samplers import sample

    comp, mean, cov = product_target(product, energy=sampler in ENERGY_SAMPLERS)
    stats: dict = {}
    x = sample(comp, n, obs=None, sampler=sampler, generator=torch.Generator().manual_seed(seed), stats=stats,
               **options).numpy()
    evals = stats.pop("evals_per_sample", None)
    if evals is None:  # ddpm / ula record nothing: one evaluation per level plus K per MCMC level
        o = SAMPLERS[sampler].resolve(comp.schedule.T, options)
        lo, hi = o.mcmc_levels() or (0, -1)
        evals = comp.schedule.T + getattr(o, "mcmc_steps", 0) * (hi - lo + 1)
    small = {k: v for k, v in stats.items() if k not in ("ess", "acceptance_by_level")}
    return {**product_errors(x, mean, cov), "evals": int(evals), **small}


def bench_products(n: int = 20000, seeds: tuple[int, ...] = (0, 1), configs=CONFIGS, log=None) -> list[dict]:
    """One row per (product, config): errors averaged over ``seeds`` (n samples each) and evaluations per sample;
    each row is also passed to ``log`` as one JSON line (default: printed)."""
    log = log or (lambda line: print(line, flush=True))
    rows = []
    for product in PRODUCTS:
        for label, sampler, options in configs:
            runs = [measure(product, sampler, n, s, **options) for s in seeds]
            rows.append({"product": product, "label": label, "sampler": sampler, "evals": runs[0]["evals"],
                         "mean_err": float(np.mean([r["mean_err"] for r in runs])),
                         "var_err": float(np.mean([r["var_err"] for r in runs])),
                         "per_seed": runs})
            log(json.dumps({k: v for k, v in rows[-1].items() if k != "per_seed"}))
    return rows


def products_section(rows: list[dict]) -> str:
    """The BENCHMARKS.md paragraph and table for :func:`bench_products`: each config's errors and evaluations."""
    from motioncomp.bench.markdown import render_rows

    table = [(r["product"], r["label"], str(r["evals"]), f"{100 * r['mean_err']:.2f}", f"{100 * r['var_err']:.2f}",
              "yes" if r["mean_err"] <= 0.01 and r["var_err"] <= 0.03 and r["evals"] <= 300 else "no")
             for r in rows]
    header = ("product", "sampler", "ε-evaluations per sample", "mean error [%]", "variance error [%]",
              "<= 1% / 3% at <= 300")
    seeds = len(rows[0]["per_seed"]) if rows else 0
    return ("Samplers on the analytic products (2d: N((5,5), I)·N((-5,-5), 4I); 3d: correlated, unequal "
            f"covariances; mean of {seeds} seed(s)):\n\n" + render_rows(table, header=header))


def render_error_plot(rows: list[dict]) -> bytes:
    """PNG bytes: error of the mean and of the variance against ε-evaluations per sample, one panel per product
    and error, one marker per sampler."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    products = sorted({r["product"] for r in rows})
    fig, axes = plt.subplots(len(products), 2, figsize=(10, 3.6 * len(products)), squeeze=False)
    for i, p in enumerate(products):
        for j, key in enumerate(("mean_err", "var_err")):
            ax = axes[i, j]
            for s in dict.fromkeys(r["sampler"] for r in rows):
                pts = sorted((r["evals"], 100 * r[key]) for r in rows if r["product"] == p and r["sampler"] == s)
                if pts:
                    ax.plot(*zip(*pts), "o-", label=s)
            ax.axhline(1.0 if key == "mean_err" else 3.0, color="gray", ls="--", lw=0.8)
            ax.axvline(300, color="gray", ls=":", lw=0.8)
            ax.set(xscale="log", yscale="log", xlabel="ε-evaluations per sample", ylabel=f"{key} (%)",
                   title=f"{p} product: {'mean' if key == 'mean_err' else 'variance'} error")
            ax.legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


if __name__ == "__main__":  # OUT_DIR [N [SAMPLER,...]]: only the configs of those samplers
    out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    torch.set_num_threads(1)
    only = sys.argv[3].split(",") if len(sys.argv) > 3 else None
    result = bench_products(n=int(sys.argv[2]) if len(sys.argv) > 2 else 20000,
                            configs=[c for c in CONFIGS if only is None or c[1] in only])
    atomic_write_json(out / "products.json", result)
    atomic_write_bytes(out / "samplers_error.png", render_error_plot(result))
