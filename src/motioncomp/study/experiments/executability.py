"""Executability: can the FR3 run what the study's policies and compositions sample?

For every sampled set of Tables I and II and Figs. 4 and 5 (each policy, composition and the
interpolate-config baseline), against the ground truth drawn at the same initial states (for a
blend, the nearer of its candidate ground truths by MMD-FK): the jerk ratio and time-optimal
duration ratio (:mod:`motioncomp.study.smoothness`; ``duration_paths`` trajectories timed, all when
None), trajectories outside the joint limits, and the first ``exec_paths`` trajectories run in MuJoCo
physics (:mod:`motioncomp.execution`): fraction executable, median max tracking error, fraction that
saturated a torque limit. One physics video per experiment. The claims are the targets for smooth
motions: jerk ratio <= 2 and duration ratio <= 1.25 for every single policy and every composition.
"""

from __future__ import annotations

from pathlib import Path

from motioncomp.study.cache import StageContext
from motioncomp.study.claims import claim
from motioncomp.study.experiments import modes, table1, table2
from motioncomp.study.figures import ratio_bars
from motioncomp.study.plan import Evaluation, Study
from motioncomp.study.smoothness import STORE, smoothness_rows
from motioncomp.study.smoothness import note as ratio_note

NAME = "executability"
TITLE = "Executability: smoothness, time-optimal duration and physics execution of every sampled set"
SOURCES = (("table1", table1, table1.plan), ("table2", table2, table2.plan),
           ("fig4", modes, lambda s: modes.plan(s, "fig4")), ("fig5", modes, lambda s: modes.plan(s, "fig5")))
JERK_TARGET, DURATION_TARGET = 2.0, 1.25
ENDPOINT_TARGETS_M = (0.005, 0.015)  # off-axis end point of samples judged against a pure reach: median, p95
MAX_DURATION_S = 10.0  # slower paths are recorded as not executable without simulating them (cost)
# Execution summary fields kept in the numbers (wall-clock ones are left out: results stay deterministic).
EXEC_FIELDS = ("n", "fraction_executable", "median_track_max_m", "fraction_saturated", "fraction_self_collision",
               "fraction_floor_collision", "median_duration_s", "reasons")


def kind(name: str) -> str:
    """``policy``, ``baseline`` (interpolate-config) or ``composition`` for a sampled set's name."""
    if name.startswith("policy "):
        return "policy"
    return "baseline" if modes.INTERP in name else "composition"


def plan(study: Study) -> Evaluation:
    """Plan (or reuse) every experiment's sets; each distinct sampled set becomes one row."""
    sets, rows, seen, videos = {}, [], set(), []
    for exp, module, planner in SOURCES:
        ev = planner(study)
        composed = []
        for name, refs in module.pairs(ev.config).items():
            if ev.sets[name] in seen:
                continue
            seen.add(ev.sets[name])
            sets[f"{exp}: {name}"] = ev.sets[name]
            sets.update({f"{exp}: {r}": ev.sets[r] for r in refs})
            rows.append({"experiment": exp, "set": name, "kind": kind(name), "refs": [f"{exp}: {r}" for r in refs]})
            if kind(name) == "composition" and len(composed) < len(study.preset.samplers):
                composed.append(name)
        videos.append(study.physics_video(exp, {n: ev.sets[n] for n in composed}))
    cfg = {"rows": rows, "exec_paths": study.preset.exec_paths, "duration_paths": study.preset.duration_paths,
           "targets": [JERK_TARGET, DURATION_TARGET],
           "endpoint_targets_m": list(ENDPOINT_TARGETS_M)}
    return Evaluation(cfg, sets, videos[: study.preset.videos_per_experiment or len(videos)])


def _execute(q, paths: int) -> dict:
    from motioncomp.execution.execute import execute_trajectories, summarize

    summary = summarize(execute_trajectories(q[:paths], max_duration_s=MAX_DURATION_S))
    return {k: summary[k] for k in EXEC_FIELDS}


def measure(ctx: StageContext, sets: dict, config: dict) -> dict:
    """Per row: the reference picked, smoothness against it, and the physics execution summary."""
    paths = config["exec_paths"]
    labels = [f"{row['experiment']}: {row['set']}" for row in config["rows"]]
    smooth = smoothness_rows(sets, {lab: row["refs"] for lab, row in zip(labels, config["rows"])},
                             config["duration_paths"], ctx.root / STORE)
    out = []
    for lab, row in zip(labels, config["rows"]):
        sm = smooth[lab]
        out.append({**{k: row[k] for k in ("experiment", "set", "kind")}, **sm,
                    "reference": sm["reference"].split(": ", 1)[1], "execution": _execute(sets[lab].q, paths)})
    return {"rows": out}


def _target_claim(rows: list[dict], group: str, key: str, target: float, what: str) -> dict:
    values = [(r["experiment"], r["set"], r[key]) for r in rows if r["kind"] == group]
    known = [v for *_, v in values if v is not None]
    worst = max(values, key=lambda v: -1 if v[2] is None else v[2]) if values else None
    met = f"{sum(v <= target for v in known)} of {len(values)} sets"
    return claim(f"every {group} sample set has {what} <= {target:g} against its ground truth (smooth-motion target)",
                 all(v <= target for v in known) if known and len(known) == len(values) else None,
                 f"{met} meet it; worst: "
                 + (f"{worst[0]} {worst[1]} at {worst[2]:.3g}." if worst and worst[2] is not None else "n/a."),
                 short=f"{group}: {what} ≤ {target:g}",
                 ours=met + (f"; worst {worst[2]:.3g}" if worst and worst[2] is not None else ""))


def _endpoint_claim(rows: list[dict], targets: list[float]) -> dict:
    reach = [r for r in rows if r["kind"] != "baseline" and r.get("endpoint")]
    med, p95 = targets
    ok = [r["endpoint"]["off_axis_median"] <= med and r["endpoint"]["off_axis_p95"] <= p95 for r in reach]
    cells = "; ".join(f"{r['experiment']} {r['set']}: {1e3 * r['endpoint']['off_axis_median']:.1f} / "
                      f"{1e3 * r['endpoint']['off_axis_p95']:.1f} mm" for r in reach)
    return claim(f"samples judged against a pure reach end on its axis: off-axis end point <= {1e3 * med:g} mm median "
                 f"and <= {1e3 * p95:g} mm at the 95th percentile", all(ok) if reach else None,
                 f"median / p95: {cells or 'no reach sets'}.", short="reach end points on the axis",
                 ours=f"{sum(ok)} of {len(reach)} sets")


def claims(numbers: dict, config: dict) -> list[dict]:
    """Jerk, duration and reach end-point targets for policies and compositions, joint limits, physics execution."""
    rows, (jt, dt) = numbers["rows"], config["targets"]
    out = [_target_claim(rows, g, k, t, w) for g in ("policy", "composition")
           for k, t, w in (("jerk_ratio", jt, "jerk ratio"), ("duration_ratio", dt, "duration ratio"))]
    out.append(_endpoint_claim(rows, config["endpoint_targets_m"]))
    outside = sum(r["outside_limits"] for r in rows)
    out.append(claim("no sampled trajectory leaves the FR3's joint limits", outside == 0,
                     f"{outside} trajectories outside, over {len(rows)} sets.", short="inside the joint limits",
                     ours=f"{outside} outside"))
    ex = [r["execution"]["fraction_executable"] for r in rows if r["kind"] != "baseline"]
    out.append(claim("at least 90% of every policy's and composition's trajectories execute in physics",
                     min(ex) >= 0.9 if ex else None,
                     f"lowest executable fraction {min(ex):.0%}, median {sorted(ex)[len(ex) // 2]:.0%} "
                     f"(first {config['exec_paths']} trajectories per set)." if ex else "no sets.",
                     short="≥ 90% executable in physics", ours=f"lowest {min(ex):.0%}" if ex else "–"))
    return out


def report(numbers: dict, config: dict) -> dict:
    """The executability table, one row per sampled set."""
    rows = []
    for r in numbers["rows"]:
        e = r["execution"]
        track = None if e["median_track_max_m"] is None else 1e3 * e["median_track_max_m"]
        ep = r.get("endpoint")
        end = [None, None] if not ep else [1e3 * ep["off_axis_median"], 1e3 * ep["off_axis_p95"]]
        rows.append([r["experiment"], r["set"], r["reference"], r["jerk_ratio"], r["duration_ratio"],
                     1e3 * r["jerk"], 1e3 * r["reference_jerk"], r["duration_s"], r["reference_duration_s"], *end,
                     r["outside_limits"], e["fraction_executable"], track, e["fraction_saturated"]])
    return {
        "title": TITLE,
        "text": (f"Every sampled set of the study against the ground truth drawn at its initial states. Targets for "
                 f"motions a robot can run: jerk ratio <= {config['targets'][0]:g}, duration ratio <= "
                 f"{config['targets'][1]:g}. {ratio_note(config)} The first {config['exec_paths']} trajectories "
                 "of each set are time-parameterised at the FR3's limits and run in MuJoCo at 1 kHz under joint "
                 "impedance with inverse-dynamics feedforward; executable = no collision, joint-limit, torque or "
                 "jerk violation and tracking error < 5 mm; a path whose time-optimal timing takes over "
                 f"{MAX_DURATION_S:g} s is counted as not executable without simulation. Off-axis end: for sets "
                 "judged against a pure reach, the distance of the final end-effector displacement from the reach "
                 "axis (median / 95th percentile over the set)."),
        "tables": [{"title": "Executability", "columns": [
            "experiment", "set", "reference", "jerk ratio", "duration ratio", "jerk [mrad/step³]",
            "reference jerk", "duration [s]", "reference duration [s]", "off-axis end median [mm]",
            "off-axis end p95 [mm]", "outside limits", "executable",
            "median max tracking [mm]", "saturated"], "rows": rows}],
    }


def figures(ctx: StageContext, sets: dict, numbers: dict, config: dict) -> list[Path]:
    """Jerk and duration ratios of every set, on a log scale, with the targets."""
    rows = numbers["rows"]
    labels = [f"{r['experiment']}: {r['set']}" for r in rows]
    return [ratio_bars(ctx.dir / "ratios.png", labels, {"jerk ratio": [r["jerk_ratio"] for r in rows],
                                                        "duration ratio": [r["duration_ratio"] for r in rows]},
                       dict(zip(("jerk ratio", "duration ratio"), config["targets"])), TITLE)]
