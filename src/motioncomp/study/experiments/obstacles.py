"""The obstacle study: composed skills in generated scenes, against rejection, MPD-style guidance and
trajectory optimisation (methods: :mod:`motioncomp.constraints.methods`, the run: :mod:`motioncomp.study.obstacle_runs`).

Two settings, the reach+x policy alone and the study's spiral (the w = 0.5 blend of reach+x and circle-yz); two
scene families per setting, ``path`` (1-3 obstacles on the raw skill's median end-effector path, kept where the
raw draws collide at least half the time) and ``clutter`` (4-8 beside it, kept where no raw draw collides).
Every method is judged on its first sample per scene. docs/obstacles.md says what each method does and how our
single-sample measure differs from Motion Planning Diffusion's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motioncomp.study.cache import StageContext
from motioncomp.study.obstacle_runs import SETTINGS
from motioncomp.study.obstacle_stages import NAME, setting_stage, video_stage
from motioncomp.study.plan import Evaluation, Study
from motioncomp.study.stagecode import code_hash

TITLE = "Obstacles: composed skills in cluttered scenes against rejection, guidance and trajectory optimisation"
OURS = ("ours ddpm", "ours ula", "ours uhmc", "ours smc", "repair")
TARGETS = {"referee_free": 0.95, "physics_ok": 0.95, "task_success": 0.95, "jerk": 3.0, "duration": 1.25,
           "seconds": 2.0}


def plan(study: Study) -> Evaluation:
    """One stage per setting (scenes, methods, judgements), two physics videos per setting, the evaluation."""
    stages = {s: setting_stage(study, s) for s in SETTINGS}
    videos = [video_stage(study, s, key, k) for s, key in stages.items() for k in range(2)]
    cfg = {"stages": stages, "n_boot": study.preset.n_boot, "seed": study.seed("mmd", NAME),
           "targets": TARGETS, "tolerances": {s: SETTINGS[s][2] for s in SETTINGS},
           "claims_code": code_hash("motioncomp.study.obstacle_claims", "motioncomp.metrics.obstacles")}
    return Evaluation(cfg, {}, videos, extra=tuple(stages.values()))



def _method_numbers(j: dict, raw: dict, q: np.ndarray, ref: np.ndarray, config: dict) -> dict:
    from motioncomp.metrics.bootstrap import mmd_bootstrap
    from motioncomp.metrics.obstacles import mean_interval, median_interval, median_ratio_interval, ratio_interval

    nb, seed = config["n_boot"], config["seed"]
    f = {k: np.array(j[k], dtype=float) for k in ("referee_free", "physics_ok", "task_success", "min_clearance")}
    ok = f["referee_free"] * f["physics_ok"] * f["task_success"]  # NaN where the method skipped the scene
    out = {k: mean_interval(v, nb, seed) for k, v in f.items()}
    out["success"] = mean_interval(ok, nb, seed)
    reachable = np.array(j["end_blocked"], dtype=float) == 0.0
    out["task_success_reachable"] = mean_interval(f["task_success"][reachable], nb, seed)
    out["end_blocked"] = float(1.0 - reachable.mean())
    attempted = np.isfinite(ok)
    q, ref = q[attempted], ref[attempted]
    out["jerk_ratio"] = ratio_interval(j["jerk"], raw["jerk"], nb, seed)
    out["duration_ratio"] = ratio_interval(j["duration"], raw["duration"], nb, seed)
    out["jerk_median_ratio"] = median_ratio_interval(j["jerk"], raw["jerk"], nb, seed)
    out["duration_median_ratio"] = median_ratio_interval(j["duration"], raw["duration"], nb, seed)
    out["end_error_mm"] = median_interval(j.get("end_error_mm", []), nb, seed)
    for g in (1.0, 100.0):
        mm = mmd_bootstrap(q, ref, n_boot=nb, seed=seed, gamma=g) if len(q) > 1 else None
        out[f"mmd_{g:g}"] = None if mm is None else {k: mm[k] for k in ("value", "low", "high")}
    out.update({k: float(j[k]) for k in ("seconds", "eps_evals", "cost_evals")})
    out["guidance_step_rad"] = j.get("guidance_step_rad")
    kept = j.get("candidates") or []
    out["candidates_per_scene"] = float(np.mean(kept)) if kept else None  # candidate scenes drawn per kept scene
    by = {}
    for n, s in zip(j["obstacles"], ok):
        if np.isfinite(s):
            by.setdefault(int(n), []).append(float(s))
    out["success_by_obstacles"] = {str(n): float(np.mean(v)) for n, v in sorted(by.items())}
    out["n"] = int(attempted.sum())
    return out


def measure(ctx: StageContext, sets: dict, config: dict) -> dict:
    """Per setting, family and method: the intervals over scenes of every measure, and the costs per sample."""
    from motioncomp.runtime.files import read_json

    out = {}
    for setting, key in config["stages"].items():
        judged, q = read_json(ctx.path(key) / "judged.json"), np.load(ctx.path(key) / "q.npz")
        out[setting] = {fam: {name: _method_numbers(j, per["raw"], q[f"{fam}/{name}"], q[f"{fam}/reference"], config)
                              for name, j in per.items()} for fam, per in judged.items()}
    return {"settings": out}


def _best(numbers: dict) -> str | None:
    """The one of ours with the highest single-sample success over the settings' path scenes (ties: the highest
    sum of the referee, physics and task rates); None when no setting has path scenes."""
    keys = ("success", "referee_free", "physics_ok", "task_success")
    score = {m: [sum(s["path"][m][k]["value"] or 0 for s in numbers["settings"].values()
                     if "path" in s and m in s["path"]) for k in keys] for m in OURS}
    score = {m: (v[0], sum(v[1:])) for m, v in score.items()}
    if not any(any(v) for v in score.values()) and not any("path" in s for s in numbers["settings"].values()):
        return None
    return max(score, key=score.get)


def claims(numbers: dict, config: dict) -> list[dict]:
    """The issue's targets, each computed from the numbers (None where a setting has no scenes)."""
    from motioncomp.study.obstacle_claims import obstacle_claims

    return obstacle_claims(numbers, config, _best(numbers))


COLUMNS = ["setting", "scenes", "method", "n", "candidates / kept scene", "referee collision-free", "executed in scene", "task success",
           "all three", "end error [mm], median", "min clearance [m]", "jerk ratio, median", "duration ratio, median",
           "MMD-FK γ=1", "MMD-FK γ=100", "guidance step [rad], median", "s / sample", "ε-evals / sample",
           "cost evals / sample"]


def report(numbers: dict, config: dict) -> dict:
    """One table: every setting, family and method with its intervals over scenes."""
    rows = []
    for setting, fams in numbers["settings"].items():
        for fam, per in fams.items():
            for name, r in per.items():
                rows.append([setting, fam, name, r["n"], r.get("candidates_per_scene"), r["referee_free"], r["physics_ok"],
                             r["task_success"], r["success"], r.get("end_error_mm"), r["min_clearance"], r.get("jerk_median_ratio"),
                             r.get("duration_median_ratio"), r["mmd_1"], r["mmd_100"], r.get("guidance_step_rad"),
                             r["seconds"], r["eps_evals"], r["cost_evals"]])
    from motioncomp.study.obstacle_claims import TEXT

    return {"title": TITLE, "text": TEXT, "tables": [{"title": "Obstacle study", "columns": COLUMNS, "rows": rows}]}


def figures(ctx: StageContext, sets: dict, numbers: dict, config: dict) -> list[Path]:
    """Single-sample success (all three) per scene family and method, with its 95% interval, one panel per setting."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    settings = [s for s, f in numbers["settings"].items() if f]
    if not settings:
        return []
    fig, axes = plt.subplots(len(settings), 1, figsize=(11, 3.2 * len(settings)), squeeze=False)
    for ax, s in zip(axes[:, 0], settings):
        fams = list(numbers["settings"][s])
        methods = list(dict.fromkeys(m for f in fams for m in numbers["settings"][s][f]))
        width = 0.8 / len(methods)
        for k, name in enumerate(methods):
            xs, ys, err = [], [], [[], []]
            for i, f in enumerate(fams):
                r = numbers["settings"][s][f].get(name)
                if r is None or r["success"]["value"] is None:
                    continue
                v = r["success"]
                xs.append(i - 0.4 + (k + 0.5) * width)
                ys.append(v["value"])
                err[0].append(v["value"] - v["low"])
                err[1].append(v["high"] - v["value"])
            ax.bar(xs, ys, width, yerr=err, capsize=1.5, label=name, color=plt.cm.tab20(k % 20))
        n = {f: next(iter(numbers["settings"][s][f].values()))["n"] for f in fams}
        ax.set_xticks(range(len(fams)), [f"{f} ({n[f]} scenes)" for f in fams])
        ax.set(title=f"{s}: first sample collision-free, executed and on task", ylabel="success", ylim=(0, 1.05))
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="center right")
    fig.tight_layout(rect=(0, 0, 0.85, 1))
    out = ctx.dir / "success_by_family.png"
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return [out]
