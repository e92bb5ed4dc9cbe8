"""The stages of the ``fewshot`` experiment: demonstrations, fits (base and DSE), the oracle grid, samples.

Each target's demonstrations are drawn per *draw* (independent seeds) at random initial states
from the shared start distribution (the largest k of the curve), and every k takes the first k
of a draw, so one draw's sets are nested. A fit stage fine-tunes the few-shot policy (a, in
``fewshot/``), trains the same DiT from scratch on the k demos alone (a', in ``scratch/``) and
writes ``fit_base.json`` (method c) and ``fit_dse.json`` (d); the oracle stage scores a dense grid
of blend weights against the ground truth at the held-out initial states with the fit's cheap
sampler (what fitting could at most reach); sample stages draw (a), (a'), (c), (d) and (e) there
with the study's sampler and precision.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.runtime.files import read_json
from motioncomp.study import layout
from motioncomp.study.cache import Stage, StageContext
from motioncomp.study.layout import Q0_FILE, SET_FILE, load_set
from motioncomp.study.plan import Study, stage_code
from motioncomp.trajectories import save_trajectories

CODE = ("motioncomp.fit", "motioncomp.sampling", "motioncomp.diffusion", "motioncomp.metrics", "motioncomp.commands.workflows",
        "motioncomp.study.experiments.fewshot_stages")
FIT_FILES = {"c": "fit_base.json", "d": "fit_dse.json"}
FEWSHOT_DIR = "fewshot"
SCRATCH_DIR = "scratch"
ORACLE_FILE = "oracle.json"


def _code() -> str:
    from motioncomp.study.cache import code_hash

    return code_hash(*CODE)


def _precision(study: Study, cfg: dict) -> dict:
    if study.precision != "fp32":  # fp32 stages keep the configs they had (as Study.samples does)
        cfg["precision"] = study.precision
    return cfg


def demos(study: Study, target: str, k: int, draw: int = 0) -> str:
    """``k`` demonstrations of ``target`` at random initial states (seeded by the target's name and ``draw``)."""
    seed = study.seed("fewshot-demos", target, *([str(draw)] if draw else []))
    cfg = {"spec": target, "n": k, "seed": seed, "code": stage_code("data")}

    def run(ctx: StageContext) -> dict:
        from motioncomp.data.generate import generate_demonstrations

        ts = generate_demonstrations(target, k, seed=cfg["seed"], progress=ctx.progress)
        save_trajectories(ctx.dir / SET_FILE, ts)
        return {"n": len(ts), "seed": cfg["seed"]}

    return study.pipeline.add(Stage(f"fewshot/demos/{layout.slug(target)}/d{draw}", f"few-shot demos {target} "
                                    f"(draw {draw})", cfg, run))


def fit(study: Study, target: str, bases: Sequence[str], k: int, draw: int, sizes: dict, check: bool) -> str:
    """Fits (c) and (d) of the policies of ``bases`` to the first ``k`` demos of ``draw``, and (a') from scratch;
    ``check`` re-scores (c)'s optimum with the study's sampler."""
    runs, demo_key = [study.policy(b) for b in bases], demos(study, target, sizes["k_max"], draw)
    per_state = max(2, -(-sizes["samples"] // k))  # about sizes["samples"] samples per evaluation
    seed = study.seed("fewshot-fit", target, str(k), *([str(draw)] if draw else []))
    cfg = _precision(study, {"target": target, "bases": list(bases), "k": k, "draw": draw,
                             "samples_per_state": per_state, "steps": sizes["steps"], "budget": sizes["budget"],
                             "finetune_steps": sizes["finetune_steps"], "scratch": dict(sizes["scratch"]),
                             "seed": seed, "check": check, "check_steps": study.preset.levels("fewshot"),
                             "code": _code()})

    def run(ctx: StageContext) -> dict:
        from motioncomp.fit.fewshot import FinetuneConfig, train_from_scratch
        from motioncomp.fit.policies import ObjectiveSettings, fit_runs
        from motioncomp.runtime.files import atomic_write_json

        ts = load_set(ctx, demo_key).subset(np.arange(k))
        paths = [ctx.path(r) for r in runs]
        settings = ObjectiveSettings(samples_per_state=per_state, steps=sizes["steps"], seed=seed,
                                     precision=study.precision)
        out = {}
        for m, dse in (("c", False), ("d", True)):
            doc = fit_runs(paths, ts, "blend", include_fewshot=dse, budget=sizes["budget"], settings=settings,
                           fewshot_out=ctx.dir / FEWSHOT_DIR, device=study.device,
                           finetune=FinetuneConfig(steps=sizes["finetune_steps"], seed=seed))
            atomic_write_json(ctx.dir / FIT_FILES[m], doc)
            out[m] = {"weights": doc["weights"], "mmd_fk": doc["mmd_fk"], "evaluations": doc["optimiser"]["evaluations"],
                      "seconds": doc["seconds"], "singles": doc["singles"]}
        scratch = FinetuneConfig(**sizes["scratch"], seed=seed)
        out["scratch"] = train_from_scratch(paths[0], ts, ctx.dir / SCRATCH_DIR, scratch, study.device)
        out["scratch"] |= scratch.to_dict()
        if check:
            out["check"] = sampler_check(paths, ts, settings, out["c"]["weights"][0], study.preset.levels("fewshot"),
                                         study.device)
        return out

    return study.pipeline.add(Stage(f"fewshot/fit/{layout.slug(target)}/k{k}/d{draw}",
                                    f"few-shot fit {target} k={k} draw {draw}", cfg, run, deps=(demo_key, *runs)))


def sampler_check(runs: Sequence[Path], ts, settings, w: float, steps: int | None, device: str) -> dict:
    """The fit objective at w - 0.1, w, w + 0.1 (clipped to [0, 1]) with the cheap sampler and with ``steps`` levels."""
    import dataclasses

    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.fit.policies import policy_objective

    policies = [load_policy(r, device) for r in runs]
    points = sorted({float(np.clip(v, 0.0, 1.0)) for v in (w - 0.1, w, w + 0.1)})
    out = {"weights": points}
    for name, s in (("cheap", settings), ("study", dataclasses.replace(settings, steps=steps))):
        objective = policy_objective(policies, ts, "blend", s)
        out[name] = [objective([v, 1.0 - v]) for v in points]
    return out


def oracle(study: Study, target: str, bases: Sequence[str], sizes: dict) -> str:
    """The best blend weight on a grid, scored by MMD-FK against ``target``'s ground truth at the held-out states."""
    q0, gt, runs = study.initial_states(), study.ground_truth(target, 0), [study.policy(b) for b in bases]
    grid = [float(v) for v in np.linspace(0.0, 1.0, sizes["grid"])]
    cfg = _precision(study, {"target": target, "bases": list(bases), "grid": grid, "steps": sizes["steps"],
                             "seed": study.seed("fewshot-oracle", target), "n": study.preset.n_eval, "code": _code()})

    def run(ctx: StageContext) -> dict:
        from motioncomp.commands.workflows import compose_policies
        from motioncomp.metrics import mmd_fk
        from motioncomp.runtime.files import atomic_write_json

        truth = load_set(ctx, gt).q
        scores = [mmd_fk(compose_policies([ctx.path(r) for r in runs], [w, 1.0 - w], n=cfg["n"],
                                          obs=str(ctx.path(q0) / Q0_FILE), seed=cfg["seed"], steps=cfg["steps"],
                                          device=study.device, precision=study.precision).q, truth) for w in grid]
        best = grid[int(np.argmin(scores))]
        doc = {"grid": grid, "mmd_fk": scores, "weight": best}
        atomic_write_json(ctx.dir / ORACLE_FILE, doc)
        return doc

    return study.pipeline.add(Stage(f"fewshot/oracle/{layout.slug(target)}", f"few-shot oracle {target}", cfg, run,
                                    deps=(q0, gt, *runs)))


def method_samples(study: Study, name: str, source: str, method: str, bases: Sequence[str]) -> str:
    """Samples at the held-out states of method ``method`` (a, s = a', c, d from a fit stage; e from an oracle stage)."""
    p, q0, runs = study.preset, study.initial_states(), [study.policy(b) for b in bases]
    cfg = _precision(study, {"method": method, "n": p.n_eval, "steps": p.levels("fewshot"),
                             "seed": study.seed("samples", name), "code": stage_code("sample")})

    def run(ctx: StageContext) -> dict:
        from motioncomp.commands.workflows import compose_policies

        base, src = [ctx.path(r) for r in runs], ctx.path(source)
        common = dict(n=cfg["n"], obs=str(ctx.path(q0) / Q0_FILE), seed=cfg["seed"], steps=cfg["steps"],
                      device=study.device, precision=study.precision)
        if method in ("a", "s"):
            alone = src / (FEWSHOT_DIR if method == "a" else SCRATCH_DIR)
            ts = compose_policies([alone], [1.0], mode="product", **common)
        elif method == "e":
            w = read_json(src / ORACLE_FILE)["weight"]
            ts = compose_policies(base, [w, 1.0 - w], **common)
        else:
            shot = [src / FEWSHOT_DIR] if method == "d" else []
            ts = compose_policies([*base, *shot], weights_from=src / FIT_FILES[method], **common)
        save_trajectories(ctx.dir / SET_FILE, ts)
        return {"n": len(ts), "weights": ts.meta["normalised_weights"]}

    return study.pipeline.add(Stage(layout.samples_key(name, "ddpm"), f"sample {name}", cfg, run,
                                    deps=(q0, source, *runs)))

