"""Table I: composing two multi-modal policies that share one primitive.

A = reach+x|reach+y and B = reach+x|reach-y share the mode reach+x. Their composition A·B,
in ``product`` mode (weights 1, 1: p_A·p_B) and in ``blend`` mode (0.5, 0.5), should sample
the shared mode. Reported per mode and sampler: MMD-FK of the composed samples to ground truths
of A, B and +X drawn at the samples' initial states (paired), the fraction whose end-effector
moved along +x (dominant axis of the final displacement) and their mean displacement length
against the +X demonstrations'. References: MMD-FK of policy A's and policy B's own samples to
+X, and each ground truth's paired noise floor (two draws at the same initial states).
"""

from __future__ import annotations

from motioncomp.experiments.claims import ci_less, claim, cm, pct, show
from motioncomp.experiments.figures import path_panels
from motioncomp.experiments.measures import MMDTable, direction_summary
from motioncomp.experiments.stages import Study
from motioncomp.metrics import DEFAULT_GAMMA

NAME = "table1"
TITLE = "Table I: composition with common primitives (A = reach+x|reach+y, B = reach+x|reach-y)"
A, B, X = "reach+x|reach+y", "reach+x|reach-y", "reach+x"
MODES = (("product", (1.0, 1.0)), ("blend", (0.5, 0.5)))
# Patil & Gopalan, Table I: MMD-FK(composed, A), (composed, B), (composed, +X).
PAPER = {"ddpm": (0.055, 0.056, 0.0578), "ula": (0.0518, 0.0529, 0.061)}


def plan(study: Study) -> str:
    """Plan Table I's stages; returns the key of its evaluation stage."""
    samplers = study.preset.samplers
    keys = {"policy A": study.samples(f"policy {A}", [A], [1.0], "product", "ddpm"),
            "policy B": study.samples(f"policy {B}", [B], [1.0], "product", "ddpm")}
    for tag, spec in (("A", A), ("B", B), ("+X", X)):
        keys[tag] = study.ground_truth(spec, 0)
        keys[tag + " (2nd draw)"] = study.ground_truth(spec, 1)
    for mode, w in MODES:
        for s in samplers:
            keys[f"{mode} {s}"] = study.samples(f"table1 AB {mode}", [A, B], w, mode, s)
    videos = study.videos(NAME, {f"AB {mode}": {s: keys[f"{mode} {s}"] for s in samplers} for mode, _ in MODES})
    p = study.preset
    cfg = {"gamma": DEFAULT_GAMMA, "n_boot": p.n_boot, "seed": study.seed("mmd", NAME), "paper": PAPER,
           "samplers": list(samplers), "figure_paths": p.figure_paths}

    def evaluate(ctx, sets, video_files):
        return _evaluate(ctx, sets, video_files, cfg)

    return study.result(NAME, cfg, keys, videos, evaluate)


def _evaluate(ctx, sets, video_files, cfg) -> dict:
    mmd = MMDTable(sets, cfg["gamma"], cfg["n_boot"], cfg["seed"])
    samplers = cfg["samplers"]
    demo = direction_summary(sets["+X"], "+x")
    rows, data = [], {"composed": {}, "references": {}, "floors": {}}
    for mode, _ in MODES:
        for s in samplers:
            c = f"{mode} {s}"
            m = {t: mmd(c, t) for t in ("A", "B", "+X")}
            d = direction_summary(sets[c], "+x")
            paper = PAPER.get(s, (None,) * 3) if mode == "product" else (None,) * 3
            rows.append([mode, s, m["A"], m["B"], m["+X"], d["fraction"], 100 * d["mean_length_m"], *paper])
            data["composed"][c] = {"mmd": m, "direction": d}
    refs = {"policy A vs +X": mmd("policy A", "+X"), "policy B vs +X": mmd("policy B", "+X"),
            "demos A vs +X": mmd("A", "+X"), "demos B vs +X": mmd("B", "+X")}
    floors = {t: mmd(t, t + " (2nd draw)") for t in ("A", "B", "+X")}
    data["references"], data["floors"], data["demo_direction"] = refs, floors, demo
    ref_rows = [[k, v] for k, v in refs.items()] + [[f"noise floor {t} (two draws)", v] for t, v in floors.items()]

    figures = []
    for mode, _ in MODES:
        path = path_panels(ctx.dir / f"paths_{mode}.png",
                           [(f"policy A: {A}", sets["policy A"]), (f"policy B: {B}", sets["policy B"])]
                           + [(f"A·B {mode} ({s})", sets[f"{mode} {s}"]) for s in samplers]
                           + [("ground truth +X", sets["+X"])],
                           f"Table I, {mode} mode", cfg["figure_paths"])
        figures.append(ctx.rel(path))

    claims = []
    best_ref = min(refs["policy A vs +X"]["value"], refs["policy B vs +X"]["value"])
    for mode, s in [(mode, s) for mode, _ in MODES for s in samplers]:
        c = data["composed"][f"{mode} {s}"]
        frac, mx = c["direction"]["fraction"], c["mmd"]["+X"]
        claims.append(claim(
            f"A·B ({mode}, {s}) samples sit in the shared mode +X",
            frac >= 0.8 and mx["value"] < best_ref,
            f"{pct(frac)} move along +x; MMD-FK to +X {show(mx)} vs policy A {show(refs['policy A vs +X'])} "
            f"and policy B {show(refs['policy B vs +X'])} to +X; floor {show(floors['+X'])}."))
    if {"ddpm", "ula"} <= set(samplers):
        d, u = data["composed"]["product ddpm"], data["composed"]["product ula"]
        lower = [ci_less(u["mmd"][t], d["mmd"][t]) for t in ("A", "B")]
        claims.append(claim(
            "ULA gives lower MMD-FK to A and to B than reverse diffusion (paper: 0.0518 < 0.055, 0.0529 < 0.056)",
            None if None in lower else all(lower),
            f"to A: ULA {show(u['mmd']['A'])} vs ddpm {show(d['mmd']['A'])}; to B: ULA {show(u['mmd']['B'])} "
            f"vs ddpm {show(d['mmd']['B'])} (inconclusive when the intervals overlap)."))
        claims.append(claim(
            "ULA gives a higher MMD-FK to +X than reverse diffusion (paper: 0.061 > 0.0578)",
            ci_less(d["mmd"]["+X"], u["mmd"]["+X"]),
            f"ULA {show(u['mmd']['+X'])} vs ddpm {show(d['mmd']['+X'])}; floor {show(floors['+X'])}."))
        dl, ul, gl = d["direction"]["mean_length_m"], u["direction"]["mean_length_m"], demo["mean_length_m"]
        claims.append(claim(
            "ULA recovers the demonstrations' displacement length better than reverse diffusion "
            "(our prototype: ddpm 8 cm, ULA 16 cm, demos 17 cm)",
            abs(ul - gl) < abs(dl - gl),
            f"mean final displacement: ddpm {cm(dl)}, ULA {cm(ul)}, +X demos {cm(gl)}."))

    return {
        "title": TITLE,
        "text": ("Composed samples at the held-out initial states; every MMD-FK is paired against ground truths "
                 "drawn at exactly those states, with a 95% bootstrap interval, gamma = "
                 f"{cfg['gamma']:g} /m^2. Absolute values depend on gamma, the horizon L and the control points, so "
                 "compare directions with the paper, not magnitudes. '+x fraction' classifies each sample by the "
                 "dominant axis of its final end-effector displacement."),
        "tables": [
            {"title": "Composed A·B", "columns": ["mode", "sampler", "MMD-FK to A", "MMD-FK to B", "MMD-FK to +X",
                                                 "+x fraction", "mean length [cm]", "paper A", "paper B", "paper +X"],
             "rows": rows, "note": f"+X demonstrations at the same initial states move {cm(demo['mean_length_m'])} "
                                   "on average. Paper values are for p_A·p_B (product). All MMD-FK paired."},
            {"title": "References and noise floors", "columns": ["comparison", "MMD-FK"], "rows": ref_rows,
             "note": "All paired (same initial states)."},
        ],
        "figures": figures,
        "videos": video_files,
        "claims": claims,
        "data": data,
    }
