"""``motioncomp bench`` section ``fit``: seconds and objective evaluations of fitting weights to 5 demonstrations.

On the last ``reproduce`` run's policies: 2 bases (reach+x, circle-yz) and 3 (plus the
reach+x|reach+y mixture), each without and with the few-shot policy (DSE: every base scored alone,
the best fine-tuned, then the fit over bases + few-shot), at the fewshot experiment's quick sizes.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from motioncomp.bench.quality import StudyRun

BASES = ("reach+x", "circle-yz", "reach+x|reach+y")
TARGET = "reach+x*0.7&circle-yz*0.3"
K = 5
SETTINGS = {"samples": 40, "steps": 10, "budget": 20, "finetune_steps": 100}  # fewshot's quick sizes


def bench_fit(run: StudyRun, log=print, k: int = K, sizes: dict = SETTINGS) -> dict:
    """Per (number of policies, DSE or not): wall seconds, objective evaluations and the fit's MMD-FK to the demos."""
    from motioncomp.data.generate import generate_demonstrations
    from motioncomp.fit.fewshot import FinetuneConfig
    from motioncomp.fit.policies import ObjectiveSettings, fit_runs

    demos = generate_demonstrations(TARGET, k, seed=0)
    settings = ObjectiveSettings(samples_per_state=max(2, -(-sizes["samples"] // k)), steps=sizes["steps"], seed=0)
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in (2, 3):
            runs = [run.policy(b) for b in BASES[:n]]
            for dse in (False, True):
                t0 = time.perf_counter()
                doc = fit_runs(runs, demos, "blend", include_fewshot=dse, budget=sizes["budget"], settings=settings,
                               fewshot_out=Path(tmp) / f"shot{n}",
                               finetune=FinetuneConfig(steps=sizes["finetune_steps"], seed=0))
                name = f"{n} policies{' + few-shot (DSE)' if dse else ''}"
                rows[name] = {"seconds": time.perf_counter() - t0, "evaluations": doc["optimiser"]["evaluations"],
                              "method": doc["optimiser"]["method"], "mmd_fk": doc["mmd_fk"],
                              "finetune_s": doc["fewshot"]["seconds"] if doc["fewshot"] else 0.0}
                log(f"[bench] fit {name}: {rows[name]['seconds']:.1f} s, {rows[name]['evaluations']} evaluations")
    return {"k": k, "target": TARGET, "sizes": dict(sizes), "rows": rows}


def fit_section(result: dict) -> str:
    """The BENCHMARKS.md paragraph and table for :func:`bench_fit`'s result (or why it was skipped)."""
    from motioncomp.bench.markdown import render_rows

    if "rows" not in result:
        return f"Fit: skipped ({result['skipped']})."
    rows = [(name, f"{r['seconds']:.1f}", str(r["evaluations"]), f"{r['finetune_s']:.1f}", r["method"],
             f"{r['mmd_fk']:.4f}") for name, r in result["rows"].items()]
    s = result["sizes"]
    return (f"Fitting weights to k = {result['k']} demonstrations of {result['target']} (the reproduce run's "
            f"policies; {s['samples']} samples per evaluation, ddpm-{s['steps']}, budget {s['budget']}, "
            f"{s['finetune_steps']} fine-tuning steps):\n\n"
            + render_rows(rows, header=("policies", "s", "evaluations", "of which fine-tuning s", "optimiser",
                                        "MMD-FK to demos")))
