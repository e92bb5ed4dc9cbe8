"""Fewer training steps: do the study's policies trained for K steps sample as well as the 2000-step ones?

For every policy of a finished ``motioncomp reproduce`` run, :func:`bench_train_steps` trains the same
policy again (same demonstrations, seed and settings, ``train-many`` with the run's preset) for each
K of ``steps``, samples it at the run's held-out initial states (ddpm at the preset's levels, the
same seed as the old policy) and scores the samples by MMD-FK to the policy's demonstrations at
each kernel width: the old policy's value with its 95% bootstrap interval, the new policy's value
and whether it lies inside, the MMD-FK between the two policies' samples (paired: same states,
same noise) and both validation losses. The trainings run side by side (``--jobs``), and the table
reports their wall time too.

``python -m motioncomp.study.train_steps RUN --steps 1000,1500 --out DIR`` prints the table as markdown.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.study.layout import RunLayout, dataset_key

SPECS = ("reach+x", "circle-yz", "circle-xy@+y", "circle-xy@-y", "circle-yz@-y", "oscillate+z",
         "reach+x|reach+y", "reach+x|reach-y")
GAMMAS = (1.0, 100.0)


def _last_val(run: Path) -> float | None:
    vals = [r["val_loss"] for r in map(json.loads, (run / "log.jsonl").read_text().splitlines()) if "val_loss" in r]
    return vals[-1] if vals else None


def _samples(run: Path, q0: Path, steps: int, seed: int):
    from motioncomp.commands.workflows import compose_policies

    return compose_policies([run], [1.0], sampler="ddpm", n=len(np.load(q0)), obs=str(q0), seed=seed, steps=steps,
                            device="cpu", precision="fp32")


def _row(spec: str, old: Path, new: Path, k: int, root: Path, levels: int, n_boot: int) -> dict:
    from motioncomp.metrics.table import MMDTable
    from motioncomp.trajectories import load_trajectories

    q0 = RunLayout(root).initial_states()
    sets = {"demos": load_trajectories(root / dataset_key(spec)), "old": _samples(old, q0, levels, 0),
            "new": _samples(new, q0, levels, 0)}
    row = {"spec": spec, "steps": k, "val_old": _last_val(old), "val_new": _last_val(new)}
    for g in GAMMAS:
        table = MMDTable(sets, gamma=g, n_boot=n_boot, seed=0)
        o, n = table("old", "demos"), table("new", "demos")
        row[f"g{g:g}"] = {"old": o, "new": n["value"], "inside": bool(o["low"] <= n["value"] <= o["high"]),
                          "between": table("new", "old")["value"]}
    return row


def bench_train_steps(root: Path, steps: Sequence[int], out: Path, specs: Sequence[str] = SPECS,
                      preset: str = "quick", levels: int = 50, n_boot: int = 200, jobs: int | None = None,
                      log=print) -> dict:
    """Rows (spec x K) comparing K-step policies with the run ``root``'s own (see the module docstring); the new
    policies train into ``out/steps<K>`` (a ``train-many`` library each, reused when already there)."""
    from motioncomp.study.skills import train_many

    rows, walls = [], {}
    for k in steps:
        t0 = time.perf_counter()
        lib = train_many(list(specs), Path(out) / f"steps{k}", preset=preset, steps=k, device="cpu", progress=False,
                         jobs=jobs, log=lambda s: None)
        walls[k] = time.perf_counter() - t0
        log(f"[bench] trained {len(specs)} policies for {k} steps in {walls[k]:.0f} s")
        for spec in specs:
            rows.append(_row(spec, RunLayout(root).policy(spec), Path(lib["runs"][spec]), k, Path(root), levels,
                             n_boot))
    return {"run_dir": str(root), "levels": levels, "n_boot": n_boot, "wall_s": walls, "rows": rows}


def markdown(result: dict) -> str:
    """The result as a markdown table: one row per policy and K."""
    head = ["policy", "K", "val loss (2000 / K)"] + [f"γ={g:g}: old [CI] / K-step (inside) / between" for g in GAMMAS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in result["rows"]:
        val = " / ".join("–" if v is None else f"{v:.4f}" for v in (r["val_old"], r["val_new"]))
        cells = [r["spec"], str(r["steps"]), val]
        for g in GAMMAS:
            m = r[f"g{g:g}"]
            o = m["old"]
            cells.append(f"{o['value']:.4f} [{o['low']:.4f}, {o['high']:.4f}] / {m['new']:.4f} "
                         f"({'yes' if m['inside'] else '**no**'}) / {m['between']:.4f}")
        lines.append("| " + " | ".join(cells) + " |")
    walls = ", ".join(f"K={k}: {s:.0f} s" for k, s in result["wall_s"].items())
    return "\n".join(lines) + f"\n\nTraining wall time (data generation included): {walls}.\n"


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m motioncomp.study.train_steps RUN --steps K[,K...] --out DIR``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--steps", default="1000,1500")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--jobs", type=int, default=None)
    a = ap.parse_args(argv)
    result = bench_train_steps(a.run, [int(s) for s in a.steps.split(",")], a.out, jobs=a.jobs)
    (a.out / "train_steps.json").write_text(json.dumps(result, indent=1))
    print(markdown(result))


if __name__ == "__main__":
    main()
