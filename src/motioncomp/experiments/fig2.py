"""Fig. 2: the 2-D toy, two Gaussians composed at weightings 1:1, 2:1 and 1:2 (``experiments.toy2d``).

One stage per sampler and per kind of expert (analytic: exact ε; learned: small MLPs), each
calling :func:`motioncomp.experiments.toy2d.toy2d` with ``preset.toy_n`` samples per weighting.
The closed form of the blend p1^w1 p2^w2 of N((5,5), I) and N((-5,-5), I) is N(w1 μ1 + w2 μ2, I).
"""

from __future__ import annotations

import numpy as np

from motioncomp.experiments.claims import claim
from motioncomp.experiments.code_hash import stage_code
from motioncomp.experiments.pipeline import Stage, StageContext
from motioncomp.experiments.stages import Study
from motioncomp.io import read_json

NAME = "toy2d"
TITLE = "Fig. 2: 2-D toy, composing two Gaussians by weighted sums of scores"
WEIGHTS = ((1.0, 1.0), (2.0, 1.0), (1.0, 2.0))
LEARNED_TOL = 0.5  # max |mean - exact mean| for learned experts (issue 4)
MEAN_SE = 4.0  # analytic experts: means within this many standard errors


def variance_tolerance(n: int) -> float:
    """Relative variance tolerance: issue 4's 10%, widened to 3 standard errors of a variance (sqrt(2/(n-1))).

    With the paper's 100 samples per weighting a sample variance is only known to about 14%, so a
    fixed 10% would fail by chance; at n >= 1800 this is the 10% of the issue.
    """
    return max(0.10, 3.0 * float(np.sqrt(2.0 / (n - 1))))


def _toy_stage(study: Study, sampler: str, analytic: bool) -> str:
    kind = "analytic" if analytic else "learned"
    cfg = {"weights": [list(w) for w in WEIGHTS], "sampler": sampler, "analytic": analytic,
           "n": study.preset.toy_n, "seed": study.seed("toy2d", sampler, kind), "code": stage_code("toy2d")}

    def run(ctx: StageContext) -> dict:
        from motioncomp.experiments.toy2d import toy2d

        toy2d(WEIGHTS, sampler, analytic, cfg["n"], ctx.dir, cfg["seed"], progress=ctx.progress)
        return {"figure": ctx.rel(ctx.dir / "toy2d.png"), "stats": ctx.rel(ctx.dir / "stats.json")}

    return study.pipeline.add(Stage(f"toy2d/{sampler}-{kind}", f"toy2d {kind} ({sampler})", cfg, run))


def plan(study: Study) -> str:
    """Plan the toy's stages; returns the key of its evaluation stage."""
    toys = {(s, a): _toy_stage(study, s, a) for s in study.preset.samplers for a in (True, False)}
    cfg = {"samplers": list(study.preset.samplers), "learned_tol": LEARNED_TOL, "toys": {f"{s} {a}": k for (s, a), k
                                                                                         in toys.items()}}
    return study.result(NAME, cfg, {}, [], lambda ctx, sets, files: _evaluate(ctx, toys), extra=list(toys.values()))


def _evaluate(ctx: StageContext, toys: dict) -> dict:
    from motioncomp.experiments.toy2d import check_against_exact

    stats = {key: read_json(ctx.path(k) / "stats.json") for key, k in toys.items()}
    rows, claims = [], []
    for (sampler, analytic), st in stats.items():
        for r in st["weightings"]:
            mean, exact = np.asarray(r["mean"]), np.asarray(r["exact_mean"])
            rows.append(["analytic" if analytic else "learned", sampler, f"{r['weights'][0]:g}:{r['weights'][1]:g}",
                         *mean.tolist(), *exact.tolist(), *np.diag(r["cov"]).tolist(), *np.diag(r["exact_cov"]).tolist(),
                         float(np.abs(mean - exact).max())])
    for sampler in sorted({s for s, _ in stats}):
        n = stats[(sampler, True)]["n"]
        tol = variance_tolerance(n)
        fails = check_against_exact(stats[(sampler, True)], mean_se=MEAN_SE, var_rel=tol)
        claims.append(claim(
            f"analytic experts ({sampler}): the blend samples N(w1 μ1 + w2 μ2, I) (means within {MEAN_SE:g} standard "
            f"errors, variances within {100 * tol:.0f}%, 3 standard errors at n = {n})", not fails,
            "; ".join(fails) or "all weightings within tolerance."))
        errs = [float(np.abs(np.asarray(r["mean"]) - np.asarray(r["exact_mean"])).max())
                for r in stats[(sampler, False)]["weightings"]]
        claims.append(claim(
            f"learned experts ({sampler}): composed means within {LEARNED_TOL} of the exact ones",
            max(errs) <= LEARNED_TOL, "largest mean error per weighting: " + ", ".join(f"{e:.3f}" for e in errs) + "."))
    return {
        "title": TITLE,
        "text": (f"Experts N((5,5), I) and N((-5,-5), I); blend weights normalised to sum 1; {n} samples per "
                 "weighting. The exact blend is N(w1 μ1 + w2 μ2, I)."),
        "tables": [{"title": "Sample statistics against the closed form",
                    "columns": ["experts", "sampler", "w1:w2", "mean x", "mean y", "exact x", "exact y", "var x",
                                "var y", "exact var x", "exact var y", "max |mean error|"], "rows": rows}],
        "figures": [ctx.rel(ctx.path(k) / "toy2d.png") for k in toys.values()],
        "claims": claims,
        "data": {f"{s} {'analytic' if a else 'learned'}": st for (s, a), st in stats.items()},
    }
