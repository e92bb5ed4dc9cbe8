"""Verdicts and claims of the ``fewshot`` experiment: (c) and (d) against both few-shot baselines, per k.

The claim under test (DSE): composing known skills with fitted weights gives more than 30% lower
MMD-FK than the few-shot policy alone. Judged on the sharp MMD-FK (gamma = 100) as each method's
excess over the noise floor (MMD-FK minus the floor's, so a method at the floor has reduction
1), draw-averaged, with paired bootstrap replicates over the held-out states:

- ``reproduced``: the paired interval of the reduction ``1 - excess(method) / excess(baseline)`` lies
  above 30% (its lower bound exceeds it), the baseline's excess being positive;
- ``did not reproduce``: that interval lies below 30% (its upper bound is under it);
- ``inconclusive``: otherwise (the interval contains 30%).

The replicates of both methods come from the same resample of the held-out states, so the reduction's
interval is paired; the two methods' own excess intervals are not, and are reported, not used.
"""

from __future__ import annotations

import numpy as np

from motioncomp.metrics.paired import interval
from motioncomp.study.claims import claim
from motioncomp.study.formatting import show

THRESHOLD = 0.3
PAIRS = [(m, b) for m in "cd" for b in "as"]  # (method, baseline)
VERDICT_HOLDS = {"reproduced": True, "did not reproduce": False, "inconclusive": None}


def verdict(method: dict, baseline: dict, floor: dict) -> dict:
    """The verdict of ``method`` against ``baseline`` (both paired-replicate entries), with the numbers behind it."""
    em, eb = (interval(r["value"] - floor["value"], r["replicates"] - floor["replicates"]) for r in (method, baseline))
    with np.errstate(divide="ignore", invalid="ignore"):
        reps = 1.0 - (method["replicates"] - floor["replicates"]) / (baseline["replicates"] - floor["replicates"])
    value = 1.0 - em["value"] / eb["value"] if eb["value"] > 0 else float("nan")
    red = interval(value, reps) if np.isfinite(reps).any() else {"value": value, "low": np.nan, "high": np.nan}
    if np.isfinite(value) and np.isfinite(red["low"]) and red["low"] > THRESHOLD:
        word = "reproduced"
    elif np.isfinite(red["high"]) and red["high"] < THRESHOLD:
        word = "did not reproduce"
    else:
        word = "inconclusive"
    return {"verdict": word, "reduction": red, "method_excess": em, "baseline_excess": eb}


def verdicts(reps_by_k: dict[str, dict], floor: dict) -> dict:
    """Per k (str) and ``"m vs b"``: :func:`verdict` of (c), (d) against (a), (a')."""
    return {k: {f"{m} vs {b}": verdict(reps[m], reps[b], floor) for m, b in PAIRS} for k, reps in reps_by_k.items()}


def _verdict_claims(tag: str, t: dict, k: str) -> list[dict]:
    names = {"a": "(a) fine-tuned", "s": "(a′) from scratch", "c": "(c) fitted composition", "d": "(d) DSE"}
    out = []
    for pair, v in t["verdicts"][k].items():
        m, b = pair.split(" vs ")
        r = v["reduction"]
        out.append(claim(
            f"{tag}, k = {k}: {names[m]} has > 30% lower sharp MMD-FK (γ = 100, excess over the floor) than "
            f"{names[b]}", VERDICT_HOLDS[v["verdict"]],
            f"{v['verdict']}: excess {show(v['method_excess'])} vs {show(v['baseline_excess'])}; reduction "
            f"{r['value']:.2f} [{r['low']:.2f}, {r['high']:.2f}].",
            short=f"{tag} k={k}: {m} > 30% below {'a′' if b == 's' else b}", paper="> 30% lower MMD-FK (DSE)",
            ours=f"{r['value']:.0%} [{r['low']:.0%}, {r['high']:.0%}]"))
    return out


def _weight_claims(tag: str, t: dict, k: str) -> list[dict]:
    fit = t["fits"][f"k{k} d0"]
    if "oracle" in t:
        wc, we = fit["c"]["weights"][0], t["oracle"]["weight"]
        return [claim(f"{tag}: the fitted blend weight (k = {k}) is within 0.1 of the oracle's", abs(wc - we) <= 0.1,
                      f"fitted w = {wc:.3f}, oracle w = {we:.3f} (grid), difference {abs(wc - we):.3f}.",
                      short=f"{tag}: fitted weight within 0.1 of the oracle's", ours=f"{wc:.3f} vs {we:.3f}")]
    if "circle-yz" in t["bases"]:
        i = t["bases"].index("circle-yz")
        w = fit["c"]["weights"][i]
        return [claim(f"{tag}: the weight fitted to circle-yz (no part of the target; k = {k}) is below 0.1",
                      w < 0.1, f"fitted weights {', '.join(f'{x:.3f}' for x in fit['c']['weights'])} over "
                      f"{', '.join(t['bases'])}.", short=f"{tag}: circle-yz weight < 0.1", ours=f"{w:.3f}")]
    return []


def _check_claim(tag: str, check: dict) -> dict:
    cheap = min(range(len(check["weights"])), key=lambda i: check["cheap"][i])
    study = min(range(len(check["weights"])), key=lambda i: check["study"][i])
    return claim(f"{tag}: the optimum found with the cheap inner sampler is still the best of its neighbours "
                 "(w ± 0.1) with the study's sampler", cheap == study,
                 f"w = {', '.join(f'{w:.3f}' for w in check['weights'])}: cheap "
                 f"{', '.join(f'{v:.4g}' for v in check['cheap'])}; study sampler "
                 f"{', '.join(f'{v:.4g}' for v in check['study'])}.",
                 short=f"{tag}: cheap-sampler optimum holds with the study's sampler",
                 ours=f"w = {check['weights'][study]:.3f}")


def claims(numbers: dict, config: dict) -> list[dict]:
    """Per target and k: (c), (d) against (a), (a'); the fitted weights at k = K; the sampler check."""
    k, out = str(config["k"]), []
    for tag, t in numbers["targets"].items():
        out += [c for kk in t["verdicts"] for c in _verdict_claims(tag, t, kk)] + _weight_claims(tag, t, k)
        if t.get("check"):
            out.append(_check_claim(tag, t["check"]))
    return out
