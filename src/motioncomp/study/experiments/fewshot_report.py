"""Tables and figures of the ``fewshot`` experiment: methods per target and k, verdicts, costs, the k curves."""

from __future__ import annotations

from pathlib import Path

from motioncomp.study.cache import StageContext
from motioncomp.study.experiments.fewshot_curve import curve_plot
from motioncomp.study.experiments.fewshot_measure import METHODS
from motioncomp.study.formatting import show

ORDER = "ascdbe"


def _weights(w: list[float] | None) -> str:
    return "–" if w is None else ", ".join(f"{v:.3f}" for v in w)


def _method_rows(tag: str, t: dict, sharp: str, wide: str) -> list[list]:
    rows, ep = [], t["endpoint_mm"]
    for k, methods in t["gammas"][sharp]["curve"].items():
        fit = t["fits"].get(f"k{k} d0")
        weights = {"c": fit["c"]["weights"], "d": fit["d"]["weights"]} if fit else {}
        if "oracle" in t:
            weights["e"] = [t["oracle"]["weight"], 1 - t["oracle"]["weight"]]
        for m in ORDER:
            if m not in methods:
                continue
            v, lo_hi = methods[m], methods[m]["spread"]
            label = f"(b) {t['gammas'][sharp]['best_single']}" if m == "b" else METHODS[m]
            end = "–" if ep is None or m not in ep["curve"][k] else f"{ep['curve'][k][m]:.1f}"
            rows.append([f"{tag} {t['spec']}", int(k), label, v, f"{lo_hi[0]:.4f} – {lo_hi[1]:.4f}", show(v["excess"]),
                         t["gammas"][wide]["curve"][k][m], end, _weights(weights.get(m))])
    return rows


def _verdict_rows(tag: str, t: dict) -> list[list]:
    return [[tag, int(k), pair.replace("vs s", "vs a′"), v["method_excess"], v["baseline_excess"],
             f"{v['reduction']['value']:.2f} [{v['reduction']['low']:.2f}, {v['reduction']['high']:.2f}]", v["verdict"]]
            for k, per in t["verdicts"].items() for pair, v in per.items()]


def _cost_rows(tag: str, t: dict) -> list[list]:
    rows = []
    for cell, f in t["fits"].items():
        rows += [[tag, cell, METHODS[m], f[m]["evaluations"], f[m]["seconds"], f[m]["mmd_fk"]] for m in "cd"]
        rows.append([tag, cell, METHODS["s"], f"{f['s']['steps']} steps", round(f["s"]["seconds"], 2), "–"])
    return rows


def report(numbers: dict, config: dict) -> dict:
    """Title, text and tables: methods per target and k, the verdicts, and the cost of fitting."""
    sharp, wide = (f"{g:g}" for g in config["gammas"])
    rows, verdicts, cost = [], [], []
    for tag, t in numbers["targets"].items():
        rows += _method_rows(tag, t, sharp, wide)
        verdicts += _verdict_rows(tag, t)
        cost += _cost_rows(tag, t)
    sz, sc = config["sizes"], config["sizes"]["scratch"]
    curve = ", ".join(config["sizes"]["curve"])
    return {
        "title": "Few-shot skills: composition weights fitted to k demonstrations (DSE)",
        "text": (f"Every method is judged at {config['n_eval']} fresh held-out initial states against a ground truth "
                 f"drawn there, with the sharp MMD-FK (γ = {sharp}) as the primary measure and γ = {wide} beside it, "
                 f"both paired, with 95% bootstrap intervals that resample the states jointly for every method "
                 f"(so differences between methods are paired too), and the mean end-point error against the "
                 f"ground truth at the same state (mm; its floor is ground truth draw 1 against draw 0). The k curve "
                 f"(k = {', '.join(map(str, sz['ks']))}, {sz['draws']} independent draws of the demonstrations) runs on "
                 f"{curve}; the other targets run k = {config['k']}, one draw. (a) is the best-fitting base policy "
                 f"fine-tuned for {sz['finetune_steps']} steps on the k demos; (a′) is the same DiT trained from "
                 f"scratch on the k demos only for {sc['steps']} steps (batch {sc['batch_size']}, lr {sc['lr']:g}). "
                 f"Fits use common random numbers, about {sz['samples']} samples per evaluation, a respaced ddpm of "
                 f"{sz['steps']} levels and at most {sz['budget']} evaluations. Samples use the study's precision "
                 f"({config['precision']}). Verdicts compare excesses over the noise floor, draw-averaged; "
                 f"their intervals hold the states' sampling noise, not the draw-to-draw spread (shown beside)."),
        "tables": [
            {"title": "Methods per target and k", "columns": [
                "target", "k", "method", f"MMD-FK γ={sharp} (draw mean)", "draws' range", "above the floor",
                f"MMD-FK γ={wide}", "end-point error [mm]", "weights (draw 0)"],
             "rows": rows, "note": "Floors per target in the verdict evidence; weights of (c), (e): the base policies, "
                                   "of (d): plus the few-shot policy."},
            {"title": "Verdicts: (c), (d) against (a), (a′)", "columns": [
                "target", "k", "method vs baseline", "method above floor", "baseline above floor",
                "reduction [95% CI]", "verdict"],
             "rows": verdicts, "note": "reproduced: the reduction's paired interval above 30%; did not reproduce: "
                                       "below 30%; inconclusive: it contains 30%."},
            {"title": "Cost of fitting", "columns": ["target", "cell", "method", "evaluations", "seconds",
                                                     "MMD-FK to demos"],
             "rows": cost, "note": "(d) includes scoring each base alone and fine-tuning the few-shot policy."},
        ],
    }


def figures(ctx: StageContext, sets: dict, numbers: dict, config: dict) -> list[Path]:
    """End-effector paths (demos, (a), (d), ground truth) at k = K, and MMD-FK against k per curve target."""
    import numpy as np

    from motioncomp.study.figures import path_panels

    k, tag = config["k"], config["sizes"]["curve"][0]
    panels = [(f"{tag}: the k = {k} demonstrations", sets[f"{tag} demos"].subset(np.arange(k))),
              (f"(a) few-shot alone, k = {k}", sets[f"{tag} k{k} d0 a"]), (f"(d) DSE, k = {k}", sets[f"{tag} k{k} d0 d"]),
              (f"ground truth {numbers['targets'][tag]['spec']}", sets[f"{tag} gt"])]
    out = [path_panels(ctx.dir / "paths.png", panels, f"Few-shot {tag}, k = {k}", config["figure_paths"])]
    sharp = f"{config['gammas'][0]:g}"
    for tag in config["sizes"]["curve"]:
        g = numbers["targets"][tag]["gammas"][sharp]
        out.append(curve_plot(ctx.dir / f"curve_{tag}.png", g["curve"], g["floor"],
                              f"Sharp MMD-FK (γ = {sharp}) against k on {tag} (band: draws' range; dotted: floor)"))
    return out
