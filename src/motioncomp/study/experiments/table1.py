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

from pathlib import Path

from motioncomp.metrics import DEFAULT_GAMMA
from motioncomp.metrics.table import MMDTable
from motioncomp.study.cache import StageContext
from motioncomp.study.claims import ci_less, claim, fraction_interval
from motioncomp.study.figures import path_panels
from motioncomp.study.formatting import cm, interval, mmd_pair, pct, pct_interval, show
from motioncomp.study.measures import direction_summary
from motioncomp.study.plan import Evaluation, Study
from motioncomp.study.smoothness import COLUMNS as RATIO_COLUMNS, note as ratio_note, ratio_cells

NAME = "table1"
TITLE = "Table I: composition with common primitives (A = reach+x|reach+y, B = reach+x|reach-y)"
A, B, X = "reach+x|reach+y", "reach+x|reach-y", "reach+x"
MODES = (("product", (1.0, 1.0)), ("blend", (0.5, 0.5)))
# Patil & Gopalan, Table I: MMD-FK(composed, A), (composed, B), (composed, +X).
PAPER = {"ddpm": (0.055, 0.056, 0.0578), "ula": (0.0518, 0.0529, 0.061)}


def plan(study: Study) -> Evaluation:
    """Plan Table I's stages; returns what its evaluation reads."""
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
           "samplers": list(samplers), "figure_paths": p.figure_paths, "duration_paths": p.duration_paths}
    return Evaluation(cfg, keys, videos)


def pairs(config: dict) -> dict[str, list[str]]:
    """Each sampled set and the ground truth its smoothness is compared with (paired, same initial states)."""
    out = {"policy A": ["A"], "policy B": ["B"]}
    out.update({f"{mode} {s}": ["+X"] for mode, _ in MODES for s in config["samplers"]})
    return out


def measure(ctx: StageContext, sets: dict, config: dict) -> dict:
    """MMD-FK and direction of each composition; references, noise floors and the +X demos' direction."""
    mmd = MMDTable(sets, config["gamma"], config["n_boot"], config["seed"])
    composed = {}
    for mode, _ in MODES:
        for s in config["samplers"]:
            c = f"{mode} {s}"
            composed[c] = {"mmd": {t: mmd(c, t) for t in ("A", "B", "+X")}, "direction": direction_summary(sets[c], "+x")}
    refs = {"policy A vs +X": mmd("policy A", "+X"), "policy B vs +X": mmd("policy B", "+X"),
            "demos A vs +X": mmd("A", "+X"), "demos B vs +X": mmd("B", "+X")}
    floors = {t: mmd(t, t + " (2nd draw)") for t in ("A", "B", "+X")}
    return {"composed": composed, "references": refs, "floors": floors,
            "demo_direction": direction_summary(sets["+X"], "+x")}


def _ula_claims(numbers: dict) -> list[dict]:
    d, u = numbers["composed"]["product ddpm"], numbers["composed"]["product ula"]
    floors, demo = numbers["floors"], numbers["demo_direction"]
    lower = [ci_less(u["mmd"][t], d["mmd"][t]) for t in ("A", "B")]
    dl, ul, gl = d["direction"]["mean_length_m"], u["direction"]["mean_length_m"], demo["mean_length_m"]
    return [
        claim("ULA gives lower MMD-FK to A and to B than reverse diffusion (paper: 0.0518 < 0.055, 0.0529 < 0.056)",
              None if None in lower else all(lower),
              f"to A: ULA {show(u['mmd']['A'])} vs ddpm {show(d['mmd']['A'])}; to B: ULA {show(u['mmd']['B'])} "
              f"vs ddpm {show(d['mmd']['B'])} (inconclusive when the intervals overlap).",
              short="ULA < ddpm in MMD-FK to A and B (product)", paper="A: 0.0518 < 0.055; B: 0.0529 < 0.056",
              ours=f"A: {mmd_pair(u['mmd']['A'], d['mmd']['A'])}; B: {mmd_pair(u['mmd']['B'], d['mmd']['B'])}"),
        claim("ULA gives a higher MMD-FK to +X than reverse diffusion (paper: 0.061 > 0.0578)",
              ci_less(d["mmd"]["+X"], u["mmd"]["+X"]),
              f"ULA {show(u['mmd']['+X'])} vs ddpm {show(d['mmd']['+X'])}; floor {show(floors['+X'])}.",
              short="ULA > ddpm in MMD-FK to +X (product)", paper="0.061 > 0.0578",
              ours=mmd_pair(u["mmd"]["+X"], d["mmd"]["+X"])),
        claim("ULA recovers the demonstrations' displacement length better than reverse diffusion "
              "(our prototype: ddpm 8 cm, ULA 16 cm, demos 17 cm)",
              abs(ul - gl) < abs(dl - gl), f"mean final displacement: ddpm {cm(dl)}, ULA {cm(ul)}, +X demos {cm(gl)}.",
              short="ULA's displacement length nearer the demos' (product)",
              paper=None, ours=f"ULA {cm(ul)}, ddpm {cm(dl)}, demos {cm(gl)}"),
    ]


def claims(numbers: dict, config: dict) -> list[dict]:
    """Each composition sits in +X; with ddpm and ula, the paper's three sampler comparisons."""
    refs, floors = numbers["references"], numbers["floors"]
    best_ref = min(refs["policy A vs +X"]["value"], refs["policy B vs +X"]["value"])
    out = []
    for mode, s in [(mode, s) for mode, _ in MODES for s in config["samplers"]]:
        c = numbers["composed"][f"{mode} {s}"]
        frac, mx = c["direction"]["fraction"], c["mmd"]["+X"]
        out.append(claim(
            f"A·B ({mode}, {s}) samples sit in the shared mode +X",
            frac >= 0.8 and mx["value"] < best_ref,
            f"{pct(frac)} move along +x; MMD-FK to +X {show(mx)} vs policy A {show(refs['policy A vs +X'])} "
            f"and policy B {show(refs['policy B vs +X'])} to +X; floor {show(floors['+X'])}.",
            short=f"A·B {mode} ({s}) samples the shared mode +X",
            paper=f"MMD-FK to +X {PAPER[s][2]}" if mode == "product" and s in PAPER else None,
            ours=f"{pct_interval(fraction_interval(frac, c['direction']['n']))} along +x; MMD-FK to +X "
                 f"{interval(mx)}"))
    if {"ddpm", "ula"} <= set(config["samplers"]):
        out += _ula_claims(numbers)
    return out


def report(numbers: dict, config: dict) -> dict:
    """Title, text, the table of compositions and the table of references and noise floors."""
    rows = []
    for mode, _ in MODES:
        for s in config["samplers"]:
            m, d = numbers["composed"][f"{mode} {s}"]["mmd"], numbers["composed"][f"{mode} {s}"]["direction"]
            paper = PAPER.get(s, (None,) * 3) if mode == "product" else (None,) * 3
            rows.append([mode, s, m["A"], m["B"], m["+X"], d["fraction"], 100 * d["mean_length_m"],
                         *ratio_cells(numbers, f"{mode} {s}"), *paper])
    ref_rows = [[k, v] for k, v in numbers["references"].items()]
    ref_rows += [[f"{p} samples vs its ground truth: jerk ratio, duration ratio", ", ".join(
        "–" if c is None else f"{c:.3g}" for c in ratio_cells(numbers, p))] for p in ("policy A", "policy B")]
    ref_rows += [[f"noise floor {t} (two draws)", v] for t, v in numbers["floors"].items()]
    return {
        "title": TITLE,
        "text": ("Composed samples at the held-out initial states; every MMD-FK is paired against ground truths "
                 "drawn at exactly those states, with a 95% bootstrap interval, gamma = "
                 f"{config['gamma']:g} /m^2. Absolute values depend on gamma, the horizon L and the control points, "
                 "so compare directions with the paper, not magnitudes. '+x fraction' classifies each sample by the "
                 "dominant axis of its final end-effector displacement."),
        "tables": [
            {"title": "Composed A·B", "columns": ["mode", "sampler", "MMD-FK to A", "MMD-FK to B", "MMD-FK to +X",
                                                 "+x fraction", "mean length [cm]", *RATIO_COLUMNS,
                                                 "paper A", "paper B", "paper +X"],
             "rows": rows, "note": f"+X demonstrations at the same initial states move "
                                   f"{cm(numbers['demo_direction']['mean_length_m'])} "
                                   "on average. Paper values are for p_A·p_B (product). All MMD-FK paired. "
                                   + ratio_note(config)},
            {"title": "References and noise floors", "columns": ["comparison", "MMD-FK"], "rows": ref_rows,
             "note": "All paired (same initial states)."},
        ],
    }


def figures(ctx: StageContext, sets: dict, numbers: dict, config: dict) -> list[Path]:
    """One path panel per mode: both policies, each sampler's A·B, and the +X ground truth."""
    return [path_panels(ctx.dir / f"paths_{mode}.png",
                        [(f"policy A: {A}", sets["policy A"]), (f"policy B: {B}", sets["policy B"])]
                        + [(f"A·B {mode} ({s})", sets[f"{mode} {s}"]) for s in config["samplers"]]
                        + [("ground truth +X", sets["+X"])],
                        f"Table I, {mode} mode", config["figure_paths"])
            for mode, _ in MODES]

