"""The numbers of the ``fewshot`` experiment: every method on held-out ground truth, paired, at two gammas.

Every set holds one trajectory per held-out initial state (row i at state i), so one paired
bootstrap over states (:func:`motioncomp.metrics.paired.paired_replicates`) serves a whole target:
all its methods, draws and its noise floor (ground-truth draw 1 against draw 0) share the same
resampled states. A (target, k) entry averages the draws' replicates (the verdict's quantity);
``spread`` is the lowest and highest draw. ``excess`` is a method's MMD-FK minus the floor's,
replicate by replicate: its distance to the noise floor of the same metric.
"""

from __future__ import annotations

import numpy as np

from motioncomp.metrics.mmd import fk_points, points_to_features
from motioncomp.metrics.paired import interval, paired_endpoint_error, paired_replicates
from motioncomp.runtime.files import read_json
from motioncomp.study.cache import StageContext
from motioncomp.study.experiments import fewshot_stages as fs
from motioncomp.study.experiments.fewshot_verdict import verdicts

METHODS = {"a": "(a) few-shot fine-tuned", "s": "(a′) few-shot from scratch", "b": "(b) best single base policy",
           "c": "(c) fitted composition", "d": "(d) fitted composition + few-shot (DSE)",
           "e": "(e) oracle weight (held-out ground truth)"}
FITTED = "ascd"  # the methods each fit stage provides


def _entry(rep: dict, floor: dict) -> dict:
    """A method's interval, and its excess over the floor with that interval."""
    return {**interval(rep["value"], rep["replicates"]),
            "excess": interval(rep["value"] - floor["value"], rep["replicates"] - floor["replicates"])}


def _mean(reps: list[dict]) -> dict:
    return {"value": float(np.mean([r["value"] for r in reps])),
            "replicates": np.mean([r["replicates"] for r in reps], axis=0)}


def _fit_summary(fit: dict) -> dict:
    out = {m: {k: fit[m][k] for k in ("weights", "mmd_fk", "evaluations", "seconds")} for m in "cd"}
    out["s"] = {k: fit["scratch"][k] for k in ("steps", "lr", "batch_size", "loss", "seconds")}
    return out


def _target(ctx: StageContext, sets: dict, config: dict, tag: str, gamma: float) -> dict:
    bases = config["targets"][tag][1]
    names = {"floor": f"{tag} gt2", **{f"policy {b}": f"policy {b}" for b in bases}}
    if f"{tag} e" in sets:
        names["e"] = f"{tag} e"
    for k, d in config["cells"][tag]:
        names |= {f"k{k} d{d} {m}": f"{tag} k{k} d{d} {m}" for m in FITTED}
    feats = {n: points_to_features(fk_points(sets[key].q)) for n, key in names.items()}
    feats["truth"] = points_to_features(fk_points(sets[f"{tag} gt"].q))
    reps = paired_replicates(feats, "truth", gamma, config["n_boot"], config["seed"] + zlib_tag(tag))
    floor = reps["floor"]
    best = min(bases, key=lambda b: reps[f"policy {b}"]["value"])
    out = {"floor": interval(floor["value"], floor["replicates"]), "best_single": best,
           "singles": {b: _entry(reps[f"policy {b}"], floor) for b in bases}, "curve": {}, "_reps": {}, "_floor": floor}
    fixed = {"b": reps[f"policy {best}"], **({"e": reps["e"]} if "e" in reps else {})}
    for k in sorted({k for k, _ in config["cells"][tag]}):
        draws = [d for kk, d in config["cells"][tag] if kk == k]
        per = {m: [reps[f"k{k} d{d} {m}"] for d in draws] for m in FITTED}
        mean = {m: _mean(v) for m, v in per.items()} | fixed
        out["_reps"][str(k)] = mean
        out["curve"][str(k)] = {m: {**_entry(r, floor), "draws": [float(x["value"]) for x in per.get(m, [r])],
                                    "spread": [float(min(x["value"] for x in per.get(m, [r]))),
                                               float(max(x["value"] for x in per.get(m, [r])))]}
                                for m, r in mean.items()}
    return out


def zlib_tag(tag: str) -> int:
    """A per-target offset of the bootstrap seed."""
    import zlib

    return zlib.crc32(tag.encode()) % 100_000


def _endpoints(sets: dict, config: dict, tag: str) -> dict | None:
    if "reach" not in config["targets"][tag][0]:
        return None
    truth = sets[f"{tag} gt"].ee_paths()
    err = lambda key: 1e3 * paired_endpoint_error(sets[key].ee_paths(), truth)  # mm
    out = {"floor": err(f"{tag} gt2"), "curve": {}}
    for k in sorted({k for k, _ in config["cells"][tag]}):
        draws = [d for kk, d in config["cells"][tag] if kk == k]
        out["curve"][str(k)] = {m: float(np.mean([err(f"{tag} k{k} d{d} {m}") for d in draws])) for m in FITTED}
    return out


def measure(ctx: StageContext, sets: dict, config: dict) -> dict:
    """Per target and gamma: every method's paired MMD-FK per k (draw mean, spread, excess over the floor),
    the end-point error (mm), the fits' weights and costs, the oracle's curve; verdict inputs under ``verdicts``."""
    out: dict = {"targets": {}}
    for tag, (spec, bases) in config["targets"].items():
        t: dict = {"spec": spec, "bases": list(bases), "gammas": {}, "endpoint_mm": _endpoints(sets, config, tag)}
        for g in config["gammas"]:
            m = _target(ctx, sets, config, tag, g)
            reps, floor = m.pop("_reps"), m.pop("_floor")
            if g == config["gammas"][0]:
                t["verdicts"] = verdicts(reps, floor)
            t["gammas"][f"{g:g}"] = m
        t["fits"] = {f"k{k} d{d}": _fit_summary(ctx.summary(config["fits"][f"{tag} k{k} d{d}"]))
                     for k, d in config["cells"][tag]}
        if tag in config["oracles"]:
            ora = read_json(ctx.path(config["oracles"][tag]) / fs.ORACLE_FILE)
            t["oracle"] = {"weight": ora["weight"], "grid": ora["grid"], "mmd_fk": ora["mmd_fk"]}
        first = ctx.summary(config["fits"][f"{tag} k{config['k']} d0"]) if [config["k"], 0] in [
            list(c) for c in config["cells"][tag]] else None
        t["check"] = first.get("check") if first else None
        out["targets"][tag] = t
    return out
