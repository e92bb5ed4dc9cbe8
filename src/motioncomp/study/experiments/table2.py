"""Table II: blending two single-primitive policies, reach+x and circle-yz, with weight w on reach.

For w in ``preset.table2_weights`` and each sampler: MMD-FK of the blend to ground truths of
reach+x and of circle-yz, and (our addition; the paper had no ground truth here) to the scaled
superposition reach+x*w & circle-yz*(1-w) and to the full spiral reach+x & circle-yz, each
beside its paired noise floor. Baselines: each policy's own rollouts against its demonstrations
(the paper's 0.01 and 0.017), and ``interpolate-config`` (joint-space average of independent
samples) at every w.
"""

from __future__ import annotations

from pathlib import Path

from motioncomp.metrics import DEFAULT_GAMMA
from motioncomp.metrics.table import MMDTable
from motioncomp.study.cache import StageContext
from motioncomp.study.claims import ci_overlap, claim
from motioncomp.study.figures import mmd_vs_weight, path_panels
from motioncomp.study.formatting import interval, mmd_pair, show
from motioncomp.study.measures import is_monotone
from motioncomp.study.plan import Evaluation, Study
from motioncomp.study.smoothness import COLUMNS as RATIO_COLUMNS, note as ratio_note, ratio_cells

NAME = "table2"
TITLE = "Table II: blending single-primitive policies (reach+x with circle-yz)"
R, C = "reach+x", "circle-yz"
SPIRAL = f"{R}&{C}"
PAPER = {"ddpm": (0.1662, 0.1393), "ula": (0.1674, 0.1394)}  # MMD-FK to reach, to circle (w = 0.5)
PAPER_BASELINE = {R: 0.01, C: 0.017}
INTERP = "interpolate-config"


def scaled_spec(w: float) -> str:
    """The ground truth of a blend at weight w: reach+x*w & circle-yz*(1-w) (a single primitive at 0 or 1)."""
    if w >= 1.0:
        return R
    if w <= 0.0:
        return C
    return f"{R}*{w:g}&{C}*{1.0 - w:g}"


def plan(study: Study) -> Evaluation:
    """Plan Table II's stages; returns what its evaluation reads."""
    p = study.preset
    weights = [float(w) for w in p.table2_weights]
    keys = {"policy reach": study.samples(f"policy {R}", [R], [1.0], "product", "ddpm"),
            "policy circle": study.samples(f"policy {C}", [C], [1.0], "product", "ddpm")}
    for tag, spec in (("reach", R), ("circle", C), ("spiral", SPIRAL), *((f"scaled {w:g}", scaled_spec(w))
                                                                         for w in weights)):
        keys[tag] = study.ground_truth(spec, 0)
        keys[f"{tag} (2nd draw)"] = study.ground_truth(spec, 1)
    for w in weights:
        for s in p.samplers:
            keys[f"{s} {w:g}"] = study.samples(f"table2 w={w:g}", [R, C], [w, 1.0 - w], "blend", s)
        keys[f"{INTERP} {w:g}"] = study.interpolate(f"table2 w={w:g}", [R, C], [w, 1.0 - w])
    blends = [w for w in weights if 0.0 < w < 1.0]
    blends.sort(key=lambda w: abs(w - 0.5))  # the middle blend first (the one kept when videos are limited)
    videos = study.videos(NAME, {f"blend w={w:g}": {s: keys[f"{s} {w:g}"] for s in p.samplers} for w in blends})
    cfg = {"gamma": DEFAULT_GAMMA, "n_boot": p.n_boot, "seed": study.seed("mmd", NAME), "paper": PAPER,
           "paper_baseline": PAPER_BASELINE, "weights": weights, "samplers": list(p.samplers),
           "figure_paths": p.figure_paths, "duration_paths": p.duration_paths}
    return Evaluation(cfg, keys, videos)


def pairs(config: dict) -> dict[str, list[str]]:
    """Each sampled set and the ground truth its smoothness is compared with: a blend at w, its scaled superposition."""
    out = {"policy reach": ["reach"], "policy circle": ["circle"]}
    for m in [*config["samplers"], INTERP]:
        out.update({f"{m} {w:g}": [f"scaled {w:g}"] for w in config["weights"]})
    return out



TARGETS = {"to reach": lambda w: "reach", "to circle": lambda w: "circle",
           "to scaled superposition": lambda w: f"scaled {w:g}", "to full spiral": lambda w: "spiral"}


def measure(ctx: StageContext, sets: dict, config: dict) -> dict:
    """MMD-FK of every method's blend at every w to each target, the noise floors, baselines and separation."""
    mmd = MMDTable(sets, config["gamma"], config["n_boot"], config["seed"])
    weights, methods = config["weights"], [*config["samplers"], INTERP]
    floors = {"to scaled superposition": [mmd(f"scaled {w:g}", f"scaled {w:g} (2nd draw)") for w in weights],
              "to full spiral": [mmd("spiral", "spiral (2nd draw)")] * len(weights),
              "to reach": [mmd("reach", "reach (2nd draw)")] * len(weights),
              "to circle": [mmd("circle", "circle (2nd draw)")] * len(weights)}
    series = {m: {t: [mmd(f"{m} {w:g}", f(w)) for w in weights] for t, f in TARGETS.items()} for m in methods}
    return {"series": series, "floors": floors,
            "baselines": {R: mmd("policy reach", "reach"), C: mmd("policy circle", "circle")},
            "baseline_floors": {R: floors["to reach"][0], C: floors["to circle"][0]},
            "separation": mmd("reach", "circle")}


def _blend_claims(numbers: dict, weights: list[float], m: str) -> list[dict]:
    series, floors = numbers["series"][m], numbers["floors"]
    to_r = [v["value"] for v in series["to reach"]]
    to_c = [v["value"] for v in series["to circle"]]
    inner = [i for i, w in enumerate(weights) if 0 < w < 1]
    sc = [series["to scaled superposition"][i]["value"] for i in inner]
    sp = [series["to full spiral"][i]["value"] for i in inner]
    fl = [floors["to scaled superposition"][i]["value"] for i in inner]
    return [
        claim(f"blends ({m}) move monotonically with w: MMD-FK to reach falls and to circle rises as w grows",
              is_monotone(to_r, increasing=False) and is_monotone(to_c, increasing=True),
              f"w = {', '.join(f'{w:g}' for w in weights)}: to reach {', '.join(f'{v:.4g}' for v in to_r)}; "
              f"to circle {', '.join(f'{v:.4g}' for v in to_c)}.", short=f"blends ({m}) move monotonically with w",
              ours=f"w {weights[0]:g}→{weights[-1]:g}: to reach {to_r[0]:.3g}→{to_r[-1]:.3g}, "
                   f"to circle {to_c[0]:.3g}→{to_c[-1]:.3g}"),
        claim(f"blends ({m}) land nearer the scaled superposition w·reach ⊕ (1-w)·circle than the full spiral",
              all(a < b for a, b in zip(sc, sp)) if inner else None,
              "; ".join(f"w={weights[i]:g}: {a:.4g} vs {b:.4g}" for i, a, b in zip(inner, sc, sp)) + ".",
              short=f"blends ({m}) nearer the scaled superposition than the spiral",
              ours="; ".join(f"w={weights[i]:g}: {a:.3g} vs {b:.3g}" for i, a, b in zip(inner, sc, sp))),
        claim(f"blends ({m}) lie within 0.01 of the scaled superposition's noise floor (our prototype's finding)",
              all(a - f <= 0.01 for a, f in zip(sc, fl)) if inner else None,
              "; ".join(f"w={weights[i]:g}: {a:.4g} (floor {f:.4g})" for i, a, f in zip(inner, sc, fl)) + ".",
              short=f"blends ({m}) within 0.01 of the superposition's floor",
              ours=f"largest excess {max(a - f for a, f in zip(sc, fl)):.3g}" if inner else None),
    ]


def claims(numbers: dict, config: dict) -> list[dict]:
    """Blends move with w and land near the scaled superposition; rollouts match demos; ULA = ddpm at w = 0.5."""
    weights, samplers = config["weights"], config["samplers"]
    out = [c for m in samplers for c in _blend_claims(numbers, weights, m)]
    base, base_floor, separation = numbers["baselines"], numbers["baseline_floors"], numbers["separation"]
    for spec in (R, C):
        bar = base_floor[spec]["value"] + 0.5 * separation["value"]
        out.append(claim(
            f"{spec} rollouts reproduce their demonstrations (paper: {PAPER_BASELINE[spec]})",
            base[spec]["value"] <= bar,
            f"MMD-FK {show(base[spec])}, floor {show(base_floor[spec])}; bar = floor + half the reach/circle "
            f"separation ({separation['value']:.4g}) = {bar:.4g}.", short=f"{spec} rollouts match their demos",
            paper=PAPER_BASELINE[spec], ours=f"{interval(base[spec])} (bar {bar:.3g})"))
    if {"ddpm", "ula"} <= set(samplers) and 0.5 in weights:
        i = weights.index(0.5)
        series = numbers["series"]
        pairs = [(series["ula"][t][i], series["ddpm"][t][i]) for t in ("to reach", "to circle")]
        out.append(claim(
            "at w = 0.5 ULA and reverse diffusion give the same MMD-FK to reach and to circle "
            "(paper: 0.1674 vs 0.1662, 0.1394 vs 0.1393)",
            all(ci_overlap(u, d) for u, d in pairs),
            "; ".join(f"{t}: ULA {show(u)} vs ddpm {show(d)}" for t, (u, d) in zip(("to reach", "to circle"), pairs))
            + " (holds when the intervals overlap).", short="ULA ≈ ddpm at w = 0.5",
            paper="reach: 0.1674 vs 0.1662; circle: 0.1394 vs 0.1393",
            ours="; ".join(f"{t[3:]}: {mmd_pair(u, d)}" for t, (u, d) in zip(("to reach", "to circle"), pairs))))
    return out


def _rows(numbers: dict, config: dict) -> tuple[list, list]:
    floors, rows = numbers["floors"], []
    for m in [*config["samplers"], INTERP]:
        s = numbers["series"][m]
        for i, w in enumerate(config["weights"]):
            paper = PAPER[m] if (m in PAPER and w == 0.5) else (None, None)
            rows.append([m, w, s["to reach"][i], s["to circle"][i], s["to scaled superposition"][i],
                         floors["to scaled superposition"][i], s["to full spiral"][i], floors["to full spiral"][i],
                         *ratio_cells(numbers, f"{m} {w:g}"), *paper])
    base_rows = [[f"{spec} rollouts vs demos", numbers["baselines"][spec], numbers["baseline_floors"][spec],
                  *ratio_cells(numbers, f"policy {tag}"), PAPER_BASELINE[spec]]
                 for spec, tag in ((R, "reach"), (C, "circle"))]
    base_rows.append(["reach+x demos vs circle-yz demos", numbers["separation"], None, None, None, None])
    return rows, base_rows


def report(numbers: dict, config: dict) -> dict:
    """Title, text, the table of blends against w and the table of baselines."""
    rows, base_rows = _rows(numbers, config)
    return {
        "title": TITLE,
        "text": ("Blends p_reach^w · p_circle^(1-w) sampled at the held-out initial states. Every MMD-FK is paired "
                 "(ground truths drawn at the samples' initial states) with a 95% bootstrap interval, gamma = "
                 f"{config['gamma']:g} /m^2; absolute values depend on gamma, L and the control points. The scaled "
                 "superposition and full-spiral ground truths are our addition; the paper had none. A blend is a "
                 "product of densities, not a superposition of motions: where one policy is sharper at a given "
                 "initial state, the product follows it (docs/measurements.md has it per state: at "
                 "w = 0.5 the reach policy is about three times wider than the circle policy, and the blend's "
                 "mean lies twice as near the precision-weighted mean as the plain average), so blends can sit "
                 "nearer the circle than the scaled superposition does."),
        "tables": [
            {"title": "Blends against w", "columns": ["method", "w (reach)", "MMD-FK to reach", "MMD-FK to circle",
                                                     "to scaled superposition", "floor (scaled)", "to full spiral",
                                                     "floor (spiral)", *RATIO_COLUMNS, "paper to reach",
                                                     "paper to circle"],
             "rows": rows, "note": "All MMD-FK paired. Paper values are for w = 0.5. interpolate-config averages "
                                   "independent ddpm samples of the two policies in joint space. Ratios against "
                                   "the scaled superposition. " + ratio_note(config)},
            {"title": "Baselines: rollouts against demonstrations", "columns": ["comparison", "MMD-FK",
                                                                              "noise floor", *RATIO_COLUMNS,
                                                                              "paper"],
             "rows": base_rows, "note": "All paired."},
        ],
    }


def figures(ctx: StageContext, sets: dict, numbers: dict, config: dict) -> list[Path]:
    """Path panels at the middle w, and MMD-FK against w with the noise floors."""
    weights, methods = config["weights"], [*config["samplers"], INTERP]
    mid = min(weights, key=lambda w: abs(w - 0.5))
    panels = ([(f"policy {R}", sets["policy reach"]), (f"policy {C}", sets["policy circle"])]
              + [(f"blend w={mid:g} ({m})", sets[f"{m} {mid:g}"]) for m in methods]
              + [(f"ground truth {R}*{mid:g}&{C}*{1 - mid:g}", sets[f"scaled {mid:g}"])])
    return [path_panels(ctx.dir / "paths.png", panels, f"Table II, w = {mid:g}", config["figure_paths"]),
            mmd_vs_weight(ctx.dir / "mmd_vs_w.png", weights, numbers["series"], numbers["floors"],
                          "MMD-FK of reach+x / circle-yz blends against w")]
