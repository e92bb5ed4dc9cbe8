"""Fig. 4 / Fig. 5 / Table III: interpolating a multi-modal policy with a circle isolates one mode.

Fig. 4 blends (reach+x|reach+y) with circle-yz (centre toward +y); Fig. 5 blends
(reach+x|reach-y) with circle-xy@-y. The paper attributes the mode that survives to
"directional similarity" between the reach and the circle's centre direction. To test that,
each experiment is also run with the circle's centre on the other side (circle-yz@-y,
circle-xy@+y): the hypothesis predicts the mode whose direction is most aligned with the centre
(largest cosine), so mirroring the centre should change the mode.

For each variant and method (each sampler, and ``interpolate-config``): the fraction of samples
nearer to each mode's ground-truth superposition (1-nearest neighbour on start-relative
end-effector paths, :func:`~motioncomp.study.measures.nearest_reference`), and MMD-FK to
each. Ground truths are the superpositions scaled by the blend weights (mode*w & circle*(1-w),
where Table II finds blends land) and the full superpositions (mode & circle).

A second hypothesis is tested beside it (:func:`~motioncomp.study.measures.mode_overlap`): the blend keeps the
mode that overlaps the circle most in joint space, where the scores are added, measured by the
gap between single-primitive demonstrations of each mode and of the circle from the same states.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motioncomp.metrics import DEFAULT_GAMMA
from motioncomp.metrics.table import MMDTable
from motioncomp.study.cache import StageContext
from motioncomp.study.claims import claim, fraction_interval, threshold
from motioncomp.study.figures import path_panels
from motioncomp.study.formatting import pct, show
from motioncomp.study.measures import agreement, mode_overlap, nearest_reference, predicted_mode
from motioncomp.study.plan import Evaluation, Study
from motioncomp.study.smoothness import COLUMNS as RATIO_COLUMNS, note as ratio_note, ratio_cells

INTERP = "interpolate-config"
FORMS = ("scaled", "full")  # ground truths scaled by the blend weights, and full superpositions
ISOLATED, NOT_ISOLATED = 0.7, 0.5  # fraction nearer one mode: >= isolates, <= does not, between: inconclusive

EXPERIMENTS = {
    "fig4": {"title": "Fig. 4 / Table III: (reach+x|reach+y) blended with circle-yz",
             "multi": "reach+x|reach+y", "circles": ("circle-yz", "circle-yz@-y")},
    "fig5": {"title": "Fig. 5 / Table III: (reach+x|reach-y) blended with circle-xy@-y",
             "multi": "reach+x|reach-y", "circles": ("circle-xy@-y", "circle-xy@+y")},
}
def superposition(mode: str, circle: str, weights: tuple[float, float] | None) -> str:
    """``mode*w1&circle*w2`` (scaled by the blend weights) or ``mode&circle`` when ``weights`` is None."""
    return f"{mode}&{circle}" if weights is None else f"{mode}*{weights[0]:g}&{circle}*{weights[1]:g}"


def plan(study: Study, name: str) -> Evaluation:
    """Plan the stages of ``fig4`` or ``fig5``; returns what its evaluation reads."""
    p, exp = study.preset, EXPERIMENTS[name]
    multi, circles = exp["multi"], exp["circles"]
    modes = multi.split("|")
    w = tuple(float(v) / sum(p.mode_weights) for v in p.mode_weights)
    keys = {"policy multi": study.samples(f"policy {multi}", [multi], [1.0], "product", "ddpm")}
    wanted = {}
    for circle in circles:
        keys[f"policy {circle}"] = study.samples(f"policy {circle}", [circle], [1.0], "product", "ddpm")
        for s in p.samplers:
            keys[f"{circle} {s}"] = study.samples(f"{name} {circle}", [multi, circle], w, "blend", s)
        keys[f"{circle} {INTERP}"] = study.interpolate(f"{name} {circle}", [multi, circle], w)
        for mode in modes:
            for form, scale in (("scaled", w), ("full", None)):
                spec = superposition(mode, circle, scale)
                keys[f"{circle} {mode} {form}"] = study.ground_truth(spec, 0)
                keys[f"{circle} {mode} {form} (2nd draw)"] = study.ground_truth(spec, 1)
        for single in (*modes, circle):  # single primitives at the same states: what the blend overlaps
            keys[f"gt {single}"] = study.ground_truth(single, 0)
        wanted[circle] = {s: keys[f"{circle} {s}"] for s in p.samplers}
    videos = study.videos(name, wanted)
    cfg = {"experiment": name, "gamma": DEFAULT_GAMMA, "n_boot": p.n_boot, "seed": study.seed("mmd", name), "weights": list(w),
           "samplers": list(p.samplers), "figure_paths": p.figure_paths, "thresholds": [ISOLATED, NOT_ISOLATED],
           "duration_paths": p.duration_paths}
    return Evaluation(cfg, keys, videos)


def pairs(config: dict) -> dict[str, list[str]]:
    """Each sampled set and its candidate ground truths: a blend's are both modes' scaled superpositions
    (the nearer is its reference), a circle policy's its own demonstrations."""
    out = {}
    for c in EXPERIMENTS[config["experiment"]]["circles"]:
        out[f"policy {c}"] = [f"gt {c}"]
        out.update({f"{c} {m}": [f"{c} {mode} scaled" for mode in _modes(config)] for m in [*config["samplers"], INTERP]})
    return out


def _circles(numbers: dict) -> dict:
    return {c: d for c, d in numbers.items() if c != "smoothness"}  # numbers per circle, without the ratio columns


def _modes(config: dict) -> list[str]:
    return EXPERIMENTS[config["experiment"]]["multi"].split("|")


def _measure_circle(mmd: MMDTable, sets: dict, config: dict, circle: str) -> dict:
    modes, methods = _modes(config), [*config["samplers"], INTERP]
    ov = mode_overlap({mode: sets[f"gt {mode}"] for mode in modes}, sets[f"gt {circle}"])
    out = {"predicted_mode": predicted_mode(modes, circle), "methods": {}, "floors": {}, "overlap": ov}
    for mode in modes:
        for form in FORMS:
            k = f"{circle} {mode} {form}"
            out["floors"][f"{mode} {form}"] = mmd(k, k + " (2nd draw)")
    for m in methods:
        s = f"{circle} {m}"
        near = {form: nearest_reference(sets[s], {mode: [sets[f"{circle} {mode} {form}"],
                                                         sets[f"{circle} {mode} {form} (2nd draw)"]]
                                                  for mode in modes}) for form in FORMS}
        dist = {f"{mode} {form}": mmd(s, f"{circle} {mode} {form}") for form in FORMS for mode in modes}
        out["methods"][m] = {"nearest": near, "mmd": dist,
                             "agreement_joint": agreement(near["scaled"]["assigned"], ov["picks_joint"])}
    return out


def measure(ctx: StageContext, sets: dict, config: dict) -> dict:
    """Per circle: the predicted mode, each method's nearest-mode fractions and MMD-FK, floors and overlap."""
    mmd = MMDTable(sets, config["gamma"], config["n_boot"], config["seed"])
    return {c: _measure_circle(mmd, sets, config, c) for c in EXPERIMENTS[config["experiment"]]["circles"]}


def _verdict(fraction: float) -> bool | None:
    return threshold(fraction, ISOLATED, NOT_ISOLATED)


def _near(numbers: dict, c: str, m: str, mode: str) -> dict:
    near = numbers[c]["methods"][m]["nearest"]["scaled"]  # the fraction nearer mode (scaled), with its interval
    return fraction_interval(near["fraction"][mode], len(near["assigned"]))


def _direction_claims(numbers: dict, m: str, fig: str) -> list[dict]:
    main, mirror = circles = list(_circles(numbers))
    pred = {c: numbers[c]["predicted_mode"] for c in circles}
    fr = {c: _near(numbers, c, m, pred[c]) for c in circles}
    out = [claim(f"blend with {c} ({m}) isolates {pred[c]}, the mode most aligned with the circle's centre direction",
                 _verdict(fr[c]["value"]), f"{pct(fr[c]['value'])} of samples nearer {pred[c]} "
                 f"(isolated: >= {pct(ISOLATED)}, not: <= {pct(NOT_ISOLATED)}).", short=f"{c} blend ({m}) keeps "
                 f"{pred[c]}", paper=f"{pred[c]} kept ({fig})" if c == main else None, ours=fr[c]) for c in circles]
    both = [_verdict(fr[c]["value"]) for c in circles]
    out.append(claim(
        f"directional similarity picks the mode ({m}): mirroring the circle's centre changes the isolated mode",
        (False if False in both else (None if None in both else True)) if pred[main] != pred[mirror] else None,
        f"{main}: {pct(fr[main]['value'])} nearer {pred[main]}; {mirror}: {pct(fr[mirror]['value'])} nearer "
        f"{pred[mirror]}.", short=f"mirroring the centre switches the mode ({m})",
        ours=f"{pred[main]} {pct(fr[main]['value'])}, {pred[mirror]} {pct(fr[mirror]['value'])}"))
    return out


def _overlap_claim(numbers: dict, m: str, c: str) -> dict:
    ov, near = numbers[c]["overlap"], numbers[c]["overlap"]["nearest_joint"]
    f = _near(numbers, c, m, near)
    return claim(
        f"our alternative to directional similarity: blend with {c} ({m}) isolates {near}, the mode whose "
        "demonstrations lie nearest the circle's in joint space (where the scores are added)", _verdict(f["value"]),
        f"{pct(f['value'])} of samples nearer {near}; mean joint gaps "
        + ", ".join(f"{k} {v:.4f} rad^2" for k, v in ov["mean_gap"]["joint"].items())
        + f"; sample by sample, {pct(numbers[c]['methods'][m]['agreement_joint'])} of samples took the mode "
        "nearest the circle at their own q0.", short=f"{c} blend ({m}) keeps the joint-nearest {near}", ours=f)


def claims(numbers: dict, config: dict) -> list[dict]:
    """Directional similarity, the joint-space overlap alternative, and interpolate-config not isolating."""
    fig = EXPERIMENTS[config["experiment"]]["title"].split(" /")[0]
    out = [c for m in config["samplers"] for c in _direction_claims(numbers, m, fig)]
    out += [_overlap_claim(numbers, m, c) for m in config["samplers"] for c in _circles(numbers)]
    for c, data in _circles(numbers).items():
        f_int = max(data["methods"][INTERP]["nearest"]["scaled"]["fraction"].values())
        mmd = show(data["methods"][INTERP]["mmd"][data["predicted_mode"] + " scaled"])
        out.append(claim(f"interpolate-config with {c} does not isolate a mode (the paper's argument against it)",
                         f_int < ISOLATED, f"its largest fraction nearer one mode is {pct(f_int)}; MMD-FK to the "
                         f"predicted mode {mmd}.", short=f"interpolate-config ({c}) isolates no mode",
                         ours=f"largest share {pct(f_int)}"))
    return out


def _rows(numbers: dict, config: dict) -> tuple[list, list, list]:
    modes, methods, w = _modes(config), [*config["samplers"], INTERP], tuple(config["weights"])
    rows, floor_rows, overlap_rows = [], [], []
    for circle, data in _circles(numbers).items():
        pred, ov, res = data["predicted_mode"], data["overlap"], data["methods"]
        floor_rows += [[superposition(mode, circle, w if form == "scaled" else None), data["floors"][f"{mode} {form}"]]
                       for mode in modes for form in FORMS]
        for m in methods:
            near, dist = res[m]["nearest"], res[m]["mmd"]
            rows.append([circle, m, *(near["scaled"]["fraction"][mode] for mode in modes), near["full"]["fraction"][pred],
                         *(dist[f"{mode} scaled"] for mode in modes), *(dist[f"{mode} full"] for mode in modes),
                         *ratio_cells(numbers, f"{circle} {m}")])
        overlap_rows.append([circle, pred, *(ov["mean_gap"]["joint"][mode] for mode in modes), ov["nearest_joint"],
                             *(ov["mean_gap"]["task"][mode] for mode in modes), ov["nearest_task"],
                             *(res[m]["nearest"]["scaled"]["fraction"][ov["nearest_joint"]] for m in config["samplers"]),
                             *(res[m]["agreement_joint"] for m in config["samplers"])])
    return rows, floor_rows, overlap_rows


OVERLAP_NOTE = (
    "gap = mean squared difference of the single-primitive demonstrations (mode vs circle) drawn from each held-out "
    "initial state: joint displacements q_t - q0, and start-relative end-effector paths. A blend keeps about "
    "pi_k^w1 * integral(p_k^w1 p_circle^w2) of mode k, so the mode that overlaps the circle most in joint space "
    "should win; per-sample agreement compares each sample's mode with the mode nearest the circle at its own q0. "
    "The mode nearest in task space follows the circle's centre, as directional similarity expects; compare which "
    "of the two the blends follow.")


def report(numbers: dict, config: dict) -> dict:
    """Title, text, and the tables of mode isolation, ground-truth noise floors and mode overlap."""
    modes, samplers, (wa, wb) = _modes(config), config["samplers"], config["weights"]
    rows, floor_rows, overlap_rows = _rows(numbers, config)
    columns = ["circle", "method", *(f"nearer {m} (scaled)" for m in modes), "nearer predicted (full)",
               *(f"MMD-FK to {m} (scaled)" for m in modes), *(f"MMD-FK to {m} (full)" for m in modes), *RATIO_COLUMNS]
    predicted = ", ".join(f"{c}: {d['predicted_mode']}" for c, d in _circles(numbers).items())
    return {
        "title": EXPERIMENTS[config["experiment"]]["title"],
        "text": (f"Blend weights {wa:g} (multi-modal policy) / {wb:g} (circle), samples at the held-out initial "
                 "states. 'nearer' fractions: each sample is assigned to the mode whose ground-truth superposition "
                 "holds its nearest neighbour by mean squared start-relative end-effector path distance. MMD-FK is "
                 f"paired with a 95% bootstrap interval, gamma = {config['gamma']:g} /m^2 (absolute values depend on "
                 "gamma, L and the control points). Scaled ground truths: mode*w & circle*(1-w); full: mode & circle."),
        "tables": [
            {"title": "Mode isolation", "columns": columns, "rows": rows,
             "note": f"All MMD-FK paired. predicted = the mode most aligned with the circle's centre direction: "
                     f"{predicted}. Ratios against the nearer scaled ground truth. " + ratio_note(config)},
            {"title": "Noise floors of the ground truths (two draws, paired)", "columns": ["ground truth", "MMD-FK"],
             "rows": floor_rows},
            {"title": "What picks the mode: overlap of each mode with the circle, from the same initial states",
             "columns": ["circle", "centre-aligned mode", *(f"joint gap {m} [rad^2]" for m in modes),
                         "nearest in joint space", *(f"task gap {m} [m^2]" for m in modes), "nearest in task space",
                         *(f"nearer joint-nearest mode ({s})" for s in samplers),
                         *(f"per-sample agreement ({s})" for s in samplers)],
             "rows": overlap_rows, "note": OVERLAP_NOTE},
        ],
    }


def figures(ctx: StageContext, sets: dict, numbers: dict, config: dict) -> list[Path]:
    """Per circle: path panels of both policies, each method's blend and each mode's scaled ground truth."""
    exp, w, out = EXPERIMENTS[config["experiment"]], tuple(config["weights"]), []
    for circle in _circles(numbers):
        panels = [(f"policy {exp['multi']}", sets["policy multi"]), (f"policy {circle}", sets[f"policy {circle}"])]
        panels += [(f"blend {w[0]:g}/{w[1]:g} ({m})", sets[f"{circle} {m}"]) for m in [*config["samplers"], INTERP]]
        panels += [(f"ground truth {superposition(mode, circle, w)}", sets[f"{circle} {mode} scaled"])
                   for mode in _modes(config)]
        out.append(path_panels(ctx.dir / f"paths_{circle.replace('@', '_')}.png", panels,
                               f"{exp['title']} — {circle}", config["figure_paths"]))
    return out
