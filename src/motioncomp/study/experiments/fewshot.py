"""Few-shot skills (DSE, Patil, Sah & Gopalan 2024): composition weights fitted to k demonstrations.

Targets are superpositions no base policy was trained on (T1, T2: reach+x with circle-yz at two
scales; T3: one mode of the multi-modal policy with the circle, as in Fig. 4; T4: reach+x with
oscillate+z fitted over three bases, circle-yz among them, where the right answer puts no weight
on the circle). For each, k demonstrations at random initial states, in independent draws, and
at the study's held-out initial states, against a ground truth drawn there: (a) the few-shot
policy alone (a base fine-tuned on the k demos), (a') the same DiT trained from scratch on the k
demos only, (b) the best single base policy, (c) the fitted blend of the base policies, (d) the
fitted blend with the few-shot policy (DSE), (e) the oracle: the best blend weight on a grid
scored against the held-out ground truth (two-base targets). k = 1 is left out: the fit's
unbiased MMD-FK and the trainer both need at least 2 demonstrations. Numbers: ``fewshot_measure``;
verdicts and claims: ``fewshot_verdict``; tables and figures: ``fewshot_report``.
"""

from __future__ import annotations

from motioncomp.metrics.mmd import DEFAULT_GAMMA, SHARP_GAMMA
from motioncomp.study.cache import code_hash
from motioncomp.study.experiments import fewshot_stages as fs
from motioncomp.study.experiments.fewshot_measure import FITTED, METHODS, measure  # noqa: F401 (the interface)
from motioncomp.study.experiments.fewshot_report import figures, report  # noqa: F401
from motioncomp.study.experiments.fewshot_verdict import claims  # noqa: F401
from motioncomp.study.plan import Evaluation, Study

NAME = "fewshot"
EVAL_CODE = tuple(f"motioncomp.study.experiments.fewshot_{m}" for m in ("measure", "verdict", "report", "curve"))
TITLE = "Few-shot skills: composition weights fitted to k demonstrations (DSE)"
TARGETS = {"T1": ("reach+x*0.7&circle-yz*0.3", ("reach+x", "circle-yz")),
           "T2": ("reach+x*0.35&circle-yz*0.65", ("reach+x", "circle-yz")),
           "T3": ("reach+y*0.5&circle-yz*0.5", ("reach+x|reach+y", "circle-yz")),
           "T4": ("reach+x*0.5&oscillate+z*0.5", ("reach+x", "oscillate+z", "circle-yz"))}
K = 5
# Per preset: samples per objective evaluation (split over the k states), the inner sampler's levels,
# the optimiser's budget, fine-tuning steps, the from-scratch training (a'), oracle grid points, the
# k curve (its ks, its draws, the targets that run it; the others run k = K, draw 0).
SCRATCH = {"smoke": {"steps": 5, "batch_size": 16, "lr": 1e-3},
           "quick": {"steps": 200, "batch_size": 32, "lr": 1e-3},
           "paper": {"steps": 2000, "batch_size": 32, "lr": 1e-3}}
SIZES = {"smoke": {"samples": 8, "steps": 5, "budget": 6, "finetune_steps": 5, "grid": 5, "ks": (2, 5), "draws": 2,
                   "curve": ("T1",)},
         "quick": {"samples": 40, "steps": 10, "budget": 20, "finetune_steps": 100, "grid": 21, "ks": (2, 5, 20),
                   "draws": 2, "curve": ("T1",)},
         "paper": {"samples": 64, "steps": 10, "budget": 30, "finetune_steps": 500, "grid": 41,
                   "ks": (2, 3, 5, 10, 20), "draws": 3, "curve": tuple(TARGETS)}}


def cells(tag: str, sizes: dict) -> list[tuple[int, int]]:
    """The (k, draw) pairs run for target ``tag``: the whole curve or (K, 0)."""
    if tag in sizes["curve"]:
        return [(k, d) for k in sizes["ks"] for d in range(sizes["draws"])]
    return [(K, 0)]


def plan(study: Study) -> Evaluation:
    """Plan the fewshot stages; returns what its evaluation reads."""
    p = study.preset
    sizes = dict(SIZES.get(p.name, SIZES["quick"]), scratch=SCRATCH.get(p.name, SCRATCH["quick"]))
    sizes["k_max"] = max(max(sizes["ks"]), K)
    keys, fits, oracles = {}, {}, {}
    for tag, (spec, bases) in TARGETS.items():
        keys[f"{tag} gt"], keys[f"{tag} gt2"] = study.ground_truth(spec, 0), study.ground_truth(spec, 1)
        keys[f"{tag} demos"] = fs.demos(study, spec, sizes["k_max"])
        for b in bases:
            keys[f"policy {b}"] = study.samples(f"policy {b}", [b], [1.0], "product", "ddpm", part="fewshot")
        if len(bases) == 2:
            oracles[tag] = fs.oracle(study, spec, bases, sizes)
            keys[f"{tag} e"] = fs.method_samples(study, f"fewshot {tag} oracle", oracles[tag], "e", bases)
        for k, d in cells(tag, sizes):
            check = tag == "T1" and k == K and d == 0
            fits[f"{tag} k{k} d{d}"] = f = fs.fit(study, spec, bases, k, d, sizes, check=check)
            for m in FITTED:
                name = f"fewshot {tag} k{k} {m}" + (f" d{d}" if d else "")
                keys[f"{tag} k{k} d{d} {m}"] = fs.method_samples(study, name, f, m, bases)
    cfg = {"gammas": [SHARP_GAMMA, DEFAULT_GAMMA], "n_boot": p.n_boot, "seed": study.seed("mmd", NAME),
           "targets": TARGETS, "k": K, "cells": {t: cells(t, sizes) for t in TARGETS}, "sizes": sizes, "fits": fits,
           "oracles": oracles, "n_eval": p.n_eval, "precision": study.precision, "figure_paths": p.figure_paths,
           "eval_code": code_hash(*EVAL_CODE)}
    return Evaluation(cfg, keys, extra=[*fits.values(), *oracles.values()])
