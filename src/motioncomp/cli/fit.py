"""``fit``: composition weights fitted to a few demonstrations (optionally with a few-shot policy, DSE)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro


def fit(
    runs: Annotated[list[Path], tyro.conf.arg(metavar="POLICY"), tyro.conf.Positional],
    demos: Path,
    out: Path = Path("FIT.json"),
    mode: Literal["blend", "product"] = "blend",
    include_fewshot: bool = False,
    fewshot_out: Optional[Path] = None,
    fewshot_steps: int = 200,
    budget: int = 30,
    samples_per_state: int = 8,
    steps: int = 10,
    seed: int = 0,
    device: str = "auto",
    overwrite: bool = False,
) -> None:
    """Fit the weights of a composition of POLICY... so that its samples match the demonstrations DEMOS.

    Args:
        runs: Policy run directories written by `motioncomp train` (one or more; they must compose).
        demos: The demonstrations (a trajectory .npz or dataset dir, at least 2); samples are drawn at their q0.
        out: The FIT.json to write: weights, mode, objective trace, seeds and the policies' content hashes.
        mode: blend (weights sum to 1) or product (weights as given, each in [0, 2]).
        include_fewshot: DSE: fine-tune the best-fitting policy on the demos and fit its weight with the others.
        fewshot_out: Run directory of the few-shot policy (default: OUT without .json, plus _fewshot).
        fewshot_steps: Fine-tuning steps of the few-shot policy.
        budget: Most objective evaluations of the optimiser.
        samples_per_state: Samples per demonstration's initial state in each evaluation.
        steps: Levels of the respaced ddpm of the inner loop (cheap; 10 by default).
        seed: Seed of the common random numbers (and of fine-tuning).
        device: auto, cpu, cuda, mps.
        overwrite: Replace an existing FIT.json at OUT (and the few-shot run directory).
    """
    from motioncomp.commands.checks import check_fit
    from motioncomp.commands.outputs import hold_outputs

    target = fewshot_out or out.with_name(out.stem + "_fewshot")
    hold_outputs([("--out", out), ("--fewshot-out", target if include_fewshot else None)],
                 lambda: check_fit(out, seed, overwrite, target if include_fewshot else None, tuple(runs), demos))
    from motioncomp.fit.fewshot import FinetuneConfig
    from motioncomp.fit.policies import ObjectiveSettings, fit_to_file

    doc = fit_to_file(runs, demos, out, mode=mode, include_fewshot=include_fewshot, budget=budget,
                      settings=ObjectiveSettings(samples_per_state=samples_per_state, steps=steps, seed=seed),
                      fewshot_out=target if include_fewshot else None,
                      finetune=FinetuneConfig(steps=fewshot_steps, seed=seed), device=device)
    shown = ", ".join(f"{w:.3f}" for w in doc["weights"])
    print(f"fitted {mode} weights [{shown}] (MMD-FK {doc['mmd_fk']:.4g}, {doc['optimiser']['evaluations']} "
          f"evaluations, {doc['seconds']:.1f} s) to {out}")


COMMANDS = {"fit": fit}
