"""Few-shot skills (DSE, Patil, Sah & Gopalan 2024): composition weights fitted to k demonstrations.

Targets are superpositions no base policy was trained on (T1, T2: reach+x with circle-yz at two
scales; T3: one mode of the multi-modal policy with the circle, as in Fig. 4). For each, k
demonstrations at random initial states, and at the study's held-out initial states, against a
ground truth drawn there: (a) the few-shot policy alone (a base fine-tuned on the k demos), (b)
the best single base policy, (c) the fitted blend of the two base policies, (d) the fitted blend
with the few-shot policy (DSE), (e) the oracle: the best blend weight on a grid scored against
the held-out ground truth. A k-sweep on T1 repeats (a), (c), (d). k = 1 is left out: the fit's
unbiased MMD-FK and the trainer both need at least 2 demonstrations.
"""

from __future__ import annotations

from pathlib import Path

from motioncomp.metrics import DEFAULT_GAMMA
from motioncomp.metrics.table import MMDTable
from motioncomp.runtime.files import read_json
from motioncomp.study.cache import StageContext
from motioncomp.study.claims import claim
from motioncomp.study.experiments import fewshot_stages as fs
from motioncomp.study.formatting import show
from motioncomp.study.plan import Evaluation, Study

NAME = "fewshot"
TITLE = "Few-shot skills: composition weights fitted to k demonstrations (DSE)"
TARGETS = {"T1": ("reach+x*0.7&circle-yz*0.3", ("reach+x", "circle-yz")),
           "T2": ("reach+x*0.35&circle-yz*0.65", ("reach+x", "circle-yz")),
           "T3": ("reach+y*0.5&circle-yz*0.5", ("reach+x|reach+y", "circle-yz"))}
K = 5
SWEEP = "T1"
# Per preset: samples per objective evaluation (split over the k states), the inner sampler's levels,
# the optimiser's budget, fine-tuning steps, oracle grid points and the sweep's k.
SIZES = {"smoke": {"samples": 8, "steps": 5, "budget": 6, "finetune_steps": 5, "grid": 5, "ks": (2, 5)},
         "quick": {"samples": 40, "steps": 10, "budget": 20, "finetune_steps": 100, "grid": 21, "ks": (2, 5, 10, 25)},
         "paper": {"samples": 64, "steps": 10, "budget": 30, "finetune_steps": 500, "grid": 41, "ks": (2, 5, 10, 25)}}
METHODS = {"a": "(a) few-shot policy alone", "b": "(b) best single base policy", "c": "(c) fitted composition",
           "d": "(d) fitted composition + few-shot (DSE)", "e": "(e) oracle weight (held-out ground truth)"}


def plan(study: Study) -> Evaluation:
    """Plan the fewshot stages; returns what its evaluation reads."""
    p = study.preset
    sizes = dict(SIZES.get(p.name, SIZES["quick"]))
    sizes["k_max"] = {t: (max(sizes["ks"]) if tag == SWEEP else K) for tag, (t, _) in TARGETS.items()}
    keys, fits, oracles = {}, {}, {}
    for tag, (spec, bases) in TARGETS.items():
        keys[f"{tag} gt"], keys[f"{tag} gt2"] = study.ground_truth(spec, 0), study.ground_truth(spec, 1)
        keys[f"{tag} demos"] = fs.demos(study, spec, sizes["k_max"][spec])
        for b in bases:
            keys[f"policy {b}"] = study.samples(f"policy {b}", [b], [1.0], "product", "ddpm")
        oracles[tag] = fs.oracle(study, spec, bases, sizes)
        keys[f"{tag} e"] = fs.method_samples(study, f"fewshot {tag} oracle", oracles[tag], "e", bases)
        for k in (sizes["ks"] if tag == SWEEP else (K,)):
            fits[f"{tag} k{k}"] = f = fs.fit(study, spec, bases, k, sizes, check=(tag == SWEEP and k == K))
            for m in "acd":
                keys[f"{tag} k{k} {m}"] = fs.method_samples(study, f"fewshot {tag} k{k} {m}", f, m, bases)
    cfg = {"gamma": DEFAULT_GAMMA, "n_boot": p.n_boot, "seed": study.seed("mmd", NAME), "targets": TARGETS,
           "k": K, "ks": list(sizes["ks"]), "sizes": sizes, "fits": fits, "oracles": oracles,
           "figure_paths": p.figure_paths}
    return Evaluation(cfg, keys, extra=[*fits.values(), *oracles.values()])


def measure(ctx: StageContext, sets: dict, config: dict) -> dict:
    """Per target: every method's MMD-FK to the held-out ground truth, the floor, fitted and oracle weights."""
    mmd = MMDTable(sets, config["gamma"], config["n_boot"], config["seed"])
    out: dict = {"targets": {}, "sweep": {}}
    for tag, (spec, bases) in config["targets"].items():
        fit = ctx.summary(config["fits"][f"{tag} k{config['k']}"])
        ora = read_json(ctx.path(config["oracles"][tag]) / fs.ORACLE_FILE)
        singles = {b: mmd(f"policy {b}", f"{tag} gt") for b in bases}
        best = min(singles, key=lambda b: singles[b]["value"])
        methods = {m: mmd(f"{tag} k{config['k']} {m}", f"{tag} gt") for m in "acd"}
        out["targets"][tag] = {
            "spec": spec, "floor": mmd(f"{tag} gt", f"{tag} gt2"), "best_single": best, "singles": singles,
            "methods": {**methods, "b": singles[best], "e": mmd(f"{tag} e", f"{tag} gt")},
            "weights": {"c": fit["c"]["weights"], "d": fit["d"]["weights"], "e": [ora["weight"], 1 - ora["weight"]]},
            "fit": {m: {k: fit[m][k] for k in ("mmd_fk", "evaluations", "seconds")} for m in "cd"},
            "oracle_curve": {"grid": ora["grid"], "mmd_fk": ora["mmd_fk"]}, "check": fit.get("check")}
    for k in config["ks"]:
        out["sweep"][str(k)] = {m: mmd(f"{SWEEP} k{k} {m}", f"{SWEEP} gt") for m in "acd"}
    return out



def _target_claims(tag: str, t: dict) -> list[dict]:
    m = t["methods"]
    a, d = m["a"]["value"], m["d"]["value"]
    best = min("cd", key=lambda x: m[x]["value"])
    v, e = m[best]["value"], m["e"]
    shown = f"(a) {show(m['a'])}, (c) {show(m['c'])}, (d) {show(m['d'])}, floor {show(t['floor'])}"
    out = [claim(f"{tag}: ({best}), the better of (c) and (d), is at least 50% below (a) on MMD-FK",
                 v <= 0.5 * a if a > 0 else None, shown + f"; ratio {v / a:.2f}." if a > 0 else shown + ".",
                 short=f"{tag}: fitted composition ≥ 50% below few-shot alone", ours=m[best]),
           claim(f"{tag}: DSE (d) is more than 30% below (a) (the DSE paper's reduction)",
                 d < 0.7 * a if a > 0 else None, shown + (f"; ratio {d / a:.2f}." if a > 0 else "."),
                 short=f"{tag}: DSE > 30% below few-shot alone", paper="> 30% lower MMD-FK (DSE)", ours=m["d"]),
           claim(f"{tag}: ({best}) lies inside (or below) the oracle's bootstrap interval",
                 v <= e["high"], f"({best}) {show(m[best])} vs oracle (e) {show(e)}.",
                 short=f"{tag}: fitted composition within the oracle's interval", ours=m[best])]
    if tag in ("T1", "T2"):
        wc, we = t["weights"]["c"][0], t["weights"]["e"][0]
        out.append(claim(f"{tag}: the fitted blend weight is within 0.1 of the oracle's", abs(wc - we) <= 0.1,
                         f"fitted w = {wc:.3f}, oracle w = {we:.3f} (grid), difference {abs(wc - we):.3f}.",
                         short=f"{tag}: fitted weight within 0.1 of the oracle's", ours=f"{wc:.3f} vs {we:.3f}"))
    return out


def claims(numbers: dict, config: dict) -> list[dict]:
    """Per target: (c)/(d) against (a) and against the oracle, weights against the oracle; the sampler check."""
    out = [c for tag, t in numbers["targets"].items() for c in _target_claims(tag, t)]
    check = numbers["targets"][SWEEP]["check"]
    if check:
        cheap = min(range(len(check["weights"])), key=lambda i: check["cheap"][i])
        study = min(range(len(check["weights"])), key=lambda i: check["study"][i])
        out.append(claim(f"{SWEEP}: the optimum found with the cheap inner sampler is still the best of its "
                         "neighbours (w ± 0.1) with the study's sampler", cheap == study,
                         f"w = {', '.join(f'{w:.3f}' for w in check['weights'])}: cheap "
                         f"{', '.join(f'{v:.4g}' for v in check['cheap'])}; study sampler "
                         f"{', '.join(f'{v:.4g}' for v in check['study'])}.",
                         short=f"{SWEEP}: cheap-sampler optimum holds with the study's sampler",
                         ours=f"w = {check['weights'][study]:.3f}"))
    return out


def _weights(w: list[float] | None) -> str:
    return "–" if w is None else ", ".join(f"{v:.3f}" for v in w)


def report(numbers: dict, config: dict) -> dict:
    """Title, text and tables: methods per target, the k-sweep, and the cost of fitting."""
    rows, cost = [], []
    for tag, t in numbers["targets"].items():
        for m, label in METHODS.items():
            label = f"(b) {t['best_single']}" if m == "b" else label
            rows.append([f"{tag} {t['spec']}", label, t["methods"][m], t["floor"], _weights(t["weights"].get(m))])
        cost += [[tag, METHODS[m], f["evaluations"], f["seconds"], f["mmd_fk"]] for m, f in t["fit"].items()]
    floor = numbers["targets"][SWEEP]["floor"]
    sweep = [[int(k), v["a"], v["c"], v["d"], floor] for k, v in numbers["sweep"].items()]
    sz = config["sizes"]
    return {
        "title": TITLE,
        "text": (f"k = {config['k']} demonstrations per target at random initial states; every MMD-FK is paired "
                 f"against a ground truth drawn at the held-out initial states, with a "
                 f"95% bootstrap interval. The few-shot policy is the best-fitting base policy (lowest MMD-FK to the "
                 f"demos at their own states) fine-tuned for {sz['finetune_steps']} steps on the k demos. Fits use "
                 f"common random numbers, about {sz['samples']} samples per evaluation over the k states, a "
                 f"respaced ddpm of {sz['steps']} levels and at most {sz['budget']} evaluations (Brent for two "
                 f"weights, Nelder-Mead for three). The oracle scores {sz['grid']} blend weights against the held-out "
                 f"ground truth with the same cheap sampler. (b) is the base policy nearest the held-out ground "
                 f"truth. k = 1 is not run: MMD-FK and training need at least 2 demonstrations."),
        "tables": [
            {"title": f"Methods at k = {config['k']}", "columns": ["target", "method", "MMD-FK (held out)",
                                                                    "noise floor", "weights (bases[, few-shot])"],
             "rows": rows, "note": "All paired. Weights of (c), (e): the two base policies; of (d): plus few-shot."},
            {"title": f"k-sweep on {SWEEP}", "columns": ["k", "(a) few-shot", "(c) fitted", "(d) DSE", "floor"],
             "rows": sweep, "note": "Demonstration sets are nested (the first k of one draw)."},
            {"title": "Cost of fitting", "columns": ["target", "method", "evaluations", "seconds", "MMD-FK to demos"],
             "rows": cost, "note": "(d) includes scoring each base alone and fine-tuning the few-shot policy."},
        ],
    }


def figures(ctx: StageContext, sets: dict, numbers: dict, config: dict) -> list[Path]:
    """End-effector paths (demos, (a), (d), ground truth) for the sweep target, and MMD-FK against k."""
    import numpy as np

    from motioncomp.study.figures import path_panels

    k, tag = config["k"], SWEEP
    panels = [(f"{tag}: the k = {k} demonstrations", sets[f"{tag} demos"].subset(np.arange(k))),
              (f"(a) few-shot alone, k = {k}", sets[f"{tag} k{k} a"]), (f"(d) DSE, k = {k}", sets[f"{tag} k{k} d"]),
              (f"ground truth {numbers['targets'][tag]['spec']}", sets[f"{tag} gt"])]
    ks = [int(v) for v in numbers["sweep"]]
    series = {METHODS[m]: [numbers["sweep"][str(v)][m] for v in ks] for m in "acd"}
    floor = [numbers["targets"][tag]["floor"]] * len(ks)
    return [path_panels(ctx.dir / "paths.png", panels, f"Few-shot {tag}, k = {k}", config["figure_paths"]),
            _sweep_plot(ctx.dir / "sweep.png", ks, series, floor, f"MMD-FK against k on {tag} (dotted: noise floor)")]


def _sweep_plot(out_png: Path, ks: list[int], series: dict[str, list[dict]], floor: list[dict], title: str) -> Path:
    import io

    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from motioncomp.runtime.files import atomic_write_bytes

    fig = Figure(figsize=(5.5, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    for i, (label, vals) in enumerate(series.items()):
        v = np.array([m["value"] for m in vals])
        err = np.array([[m["value"] - m["low"], m["high"] - m["value"]] for m in vals]).T
        ax.errorbar(ks, v, yerr=np.maximum(err, 0), marker="o", ms=4, capsize=3, color=f"C{i}", label=label)
    ax.plot(ks, [m["value"] for m in floor], ":", color="k", lw=1, label="noise floor")
    ax.set_xscale("log")
    ax.set_xticks(ks, [str(k) for k in ks])
    ax.set_xlabel("k (demonstrations)")
    ax.set_ylabel("MMD-FK (paired, held out)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    atomic_write_bytes(Path(out_png), buf.getvalue())
    return Path(out_png)
