"""Fig. 2: the 2-D toy, two Gaussians composed at weightings 1:1, 2:1 and 1:2.

One stage per sampler and per kind of expert (analytic: exact ε; learned: small MLPs), each
calling :func:`motioncomp.toy.toy2d.toy2d` with ``preset.toy_n`` samples per weighting. The
closed form of the blend p1^w1 p2^w2 of N((5,5), I) and N((-5,-5), I) is N(w1 μ1 + w2 μ2, I).
The tolerances are explained in ``docs/measurements.md``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motioncomp.runtime.files import read_json
from motioncomp.study.cache import Stage, StageContext
from motioncomp.study.claims import claim
from motioncomp.study.layout import toy_key
from motioncomp.study.plan import Evaluation, Study, stage_code

TITLE = "Fig. 2: 2-D toy, composing two Gaussians by weighted sums of scores"
WEIGHTS = ((1.0, 1.0), (2.0, 1.0), (1.0, 2.0))
LEARNED_TOL = 0.5  # max |mean - exact mean| for learned experts
MEAN_SE = 4.0  # analytic experts: means within this many standard errors
KINDS = {True: "analytic", False: "learned"}


def variance_tolerance(n: int) -> float:
    """Relative variance tolerance: 10%, widened to 3 standard errors of a sample variance (sqrt(2/(n-1)))."""
    return max(0.10, 3.0 * float(np.sqrt(2.0 / (n - 1))))


def _toy_stage(study: Study, sampler: str, analytic: bool) -> str:
    kind = KINDS[analytic]
    cfg = {"weights": [list(w) for w in WEIGHTS], "sampler": sampler, "analytic": analytic,
           "n": study.preset.toy_n, "seed": study.seed("toy2d", sampler, kind), "code": stage_code("toy2d")}

    def run(ctx: StageContext) -> dict:
        from motioncomp.toy.toy2d import toy2d

        toy2d(WEIGHTS, sampler, analytic, cfg["n"], ctx.dir, cfg["seed"], progress=ctx.progress)
        return {"figure": ctx.rel(ctx.dir / "toy2d.png"), "stats": ctx.rel(ctx.dir / "stats.json")}

    return study.pipeline.add(Stage(toy_key(sampler, kind), f"toy2d {kind} ({sampler})", cfg, run))


def plan(study: Study) -> Evaluation:
    """Plan the toy's stages; returns what its evaluation reads."""
    toys = {f"{s} {KINDS[a]}": _toy_stage(study, s, a) for s in study.preset.samplers for a in (True, False)}
    cfg = {"samplers": list(study.preset.samplers), "learned_tol": LEARNED_TOL, "toys": toys}
    return Evaluation(cfg, extra=list(toys.values()))


def measure(ctx: StageContext, sets: dict, config: dict) -> dict:
    """Each toy run's statistics (``stats.json``), keyed ``"<sampler> <analytic|learned>"``."""
    return {name: read_json(ctx.path(key) / "stats.json") for name, key in config["toys"].items()}


def _max_errors(stats: dict) -> list[float]:
    return [float(np.abs(np.asarray(r["mean"]) - np.asarray(r["exact_mean"])).max()) for r in stats["weightings"]]


def _worst(stats: dict) -> str:
    """The largest mean error in standard errors and the largest relative variance error over the weightings."""
    se = max(float((np.abs(np.subtract(r["mean"], r["exact_mean"])) / np.asarray(r["mean_se"])).max())
             for r in stats["weightings"])
    var = max(float(np.abs(np.diag(r["cov"]) / np.diag(r["exact_cov"]) - 1).max()) for r in stats["weightings"])
    return f"mean off by ≤ {se:.1f} SE, variance by ≤ {100 * var:.0f}%"


def claims(numbers: dict, config: dict) -> list[dict]:
    """Per sampler: analytic experts match the closed form; learned experts' means lie within ``LEARNED_TOL``."""
    from motioncomp.toy.toy2d import check_against_exact

    out = []
    for sampler in sorted({name.split(" ")[0] for name in numbers}):
        analytic = numbers[f"{sampler} analytic"]
        n = analytic["n"]
        tol = variance_tolerance(n)
        fails = check_against_exact(analytic, mean_se=MEAN_SE, var_rel=tol)
        out.append(claim(
            f"analytic experts ({sampler}): the blend samples N(w1 μ1 + w2 μ2, I) (means within {MEAN_SE:g} standard "
            f"errors, variances within {100 * tol:.0f}%, 3 standard errors at n = {n})", not fails,
            "; ".join(fails) or "all weightings within tolerance.", short=f"analytic experts ({sampler}) blend "
            "to the closed form", paper="closed form (Fig. 2, plot)", ours=_worst(analytic)))
        errs = _max_errors(numbers[f"{sampler} learned"])
        out.append(claim(
            f"learned experts ({sampler}): composed means within {LEARNED_TOL} of the exact ones",
            max(errs) <= LEARNED_TOL, "largest mean error per weighting: " + ", ".join(f"{e:.3f}" for e in errs) + ".",
            short=f"learned experts ({sampler}) blend to the closed form", paper="closed form (Fig. 2, plot)",
            ours=f"largest |mean error| {max(errs):.3f} (tolerance {LEARNED_TOL:g})"))
    return out


def report(numbers: dict, config: dict) -> dict:
    """Title, text and the table of sample statistics against the closed form."""
    rows = []
    for name, st in numbers.items():
        sampler, kind = name.split(" ")
        for r, err in zip(st["weightings"], _max_errors(st)):
            rows.append([kind, sampler, f"{r['weights'][0]:g}:{r['weights'][1]:g}", *r["mean"], *r["exact_mean"],
                         *np.diag(r["cov"]).tolist(), *np.diag(r["exact_cov"]).tolist(), err])
    n = next(iter(numbers.values()))["n"]
    return {
        "title": TITLE,
        "text": (f"Experts N((5,5), I) and N((-5,-5), I); blend weights normalised to sum 1; {n} samples per "
                 "weighting. The exact blend is N(w1 μ1 + w2 μ2, I)."),
        "tables": [{"title": "Sample statistics against the closed form",
                    "columns": ["experts", "sampler", "w1:w2", "mean x", "mean y", "exact x", "exact y", "var x",
                                "var y", "exact var x", "exact var y", "max |mean error|"], "rows": rows}],
    }


def figures(ctx: StageContext, sets: dict, numbers: dict, config: dict) -> list[Path]:
    """The figure each toy run drew (``toy2d.png``)."""
    return [ctx.path(key) / "toy2d.png" for key in config["toys"].values()]
