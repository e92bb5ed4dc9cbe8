"""The obstacle study's claims (the issue's targets, judged from the numbers) and its report text."""

from __future__ import annotations

from motioncomp.study.claims import ci_overlap, claim

TEXT = ("Each method's first sample per scene (single-sample success, the strict measure), judged by an independent "
        "referee (MuJoCo's collision meshes at every 1 kHz state of the toppra-timed, jerk-limited command stream; "
        "not the spheres the gradients use), executed in MuJoCo physics in the scene (executable, no obstacle "
        "contact), and for the task: the final end-effector position within the setting's tolerance (reach 2 cm, "
        "spiral 3 cm) of the raw skill's median end point from that start. 'All three' is the conjunction. 'End "
        "blocked': the fraction of scenes where at least half of the raw draws' final poses touch an obstacle, so "
        "that end point cannot be reached collision-free; 'task success, end reachable' is over the other scenes. "
        "Intervals: 95% bootstrap over scenes; ratios are of means against the raw skill at the same scenes; MMD-FK "
        "against a second raw draw at the same starts (the raw row is the noise floor). Methods: raw (ddpm), "
        "rejection (first of the draws whose sample states touch no obstacle), mpd (DDIM 15 steps, cost gradient "
        "on the x0 estimate on the last 25% of levels, 4 inner steps, weight 10 on the obstacle and goal terms "
        "plus smoothness; the goal is the task's target), ours (the constraint expert of the obstacles and the same "
        "goal, composed with the skill under ula / uhmc; smc with 4 particles also twists its weights with the "
        "cost), trajopt (gradient descent on the mpd cost over the raw sample's control points). "
        "ompl (RRT-Connect from q0 to the raw sample's final joint state, 1 s, MuJoCo collision checks, OMPL's "
        "simplification; scenes whose goal state collides are skipped and count in none of its measures; a scene "
        "with no plan keeps the raw path). MPD counts a scene solved when any of 100 samples is collision-free; our "
        "measure asks the first sample to be collision-free, executable and on task. Details: docs/obstacles.md.")


def _verdict(ok: list) -> bool | None:
    """False if any setting fails, else None if one has no numbers (or none does), else True."""
    if False in ok:
        return False
    return None if None in ok or not ok else True


def _get(numbers: dict, setting: str, fam: str, method: str) -> dict | None:
    return numbers["settings"].get(setting, {}).get(fam, {}).get(method)


def _targets_claim(numbers: dict, t: dict, best: str) -> dict:
    cells, ok = [], []
    for s in numbers["settings"]:
        r = _get(numbers, s, "path", best)
        if r is None:
            ok.append(None)
            continue
        v = {k: r[k]["value"] for k in ("referee_free", "physics_ok", "task_success")}
        ok.append(all(x is not None and x >= t[k] for k, x in v.items()))
        cells.append(f"{s}: " + ", ".join(f"{k} {x:.0%}" if x is not None else f"{k} –" for k, x in v.items()))
    holds = _verdict(ok)
    return claim(f"the better of ours ({best}) is >= {t['referee_free']:.0%} referee collision-free, "
                 f">= {t['physics_ok']:.0%} executable in the scene and >= {t['task_success']:.0%} on task, single "
                 "sample, on both settings", holds, "; ".join(cells) + ".", short="ours: free / executed / task",
                 paper="MPD: 93% (any of 100 samples collision-free)", ours="; ".join(cells))


def _ratio_claim(numbers: dict, t: dict, best: str) -> dict:
    cells, ok = [], []
    for s in numbers["settings"]:
        r = _get(numbers, s, "path", best)
        if r is None or r["jerk_ratio"]["value"] is None or r["duration_ratio"]["value"] is None:
            ok.append(None)
            continue
        ok.append(r["jerk_ratio"]["value"] <= t["jerk"] and r["duration_ratio"]["value"] <= t["duration"])
        cells.append(f"{s}: jerk {r['jerk_ratio']['value']:.2f}, duration {r['duration_ratio']['value']:.2f}")
    return claim(f"ours ({best}): jerk ratio <= {t['jerk']:g} and duration ratio <= {t['duration']:g} against the "
                 "raw skill", _verdict(ok), "; ".join(cells) + ".", short="ours: smooth and fast", ours="; ".join(cells))


def _seconds_claim(numbers: dict, t: dict, best: str) -> dict:
    cells, ok = [], []
    for s in numbers["settings"]:
        r, raw = _get(numbers, s, "path", best), _get(numbers, s, "path", "raw")
        if r is None or raw is None:
            ok.append(None)
            continue
        sec = r["seconds"] / max(raw["seconds"], 1e-12)
        ok.append(sec <= t["seconds"])
        cells.append(f"{s}: {sec:.1f}x the raw seconds ({r['seconds']:.3g} s against {raw['seconds']:.3g} s)")
    return claim(f"ours ({best}) costs <= {t['seconds']:g}x the raw skill's seconds per sample (same batch size; "
                 "wall clock on this machine)", _verdict(ok), "; ".join(cells) + ".", short="ours: cheap",
                 ours="; ".join(cells), timed=True)


def _per_setting(numbers: dict, fam: str, a: str, b: str, judge) -> tuple[bool | None, list[str]]:
    """``judge(r_a, r_b) -> (ok, cell)`` on every setting with MMD numbers for both methods; None if one lacks them."""
    cells, ok = [], []
    for s in numbers["settings"]:
        ra, rb = _get(numbers, s, fam, a), _get(numbers, s, fam, b)
        if ra is None or rb is None or ra["mmd_1"] is None or rb["mmd_1"] is None:
            ok.append(None)
            continue
        good, cell = judge(ra, rb)
        ok.append(good)
        cells.append(f"{s}: {cell}")
    return _verdict(ok), cells


def _mpd_claim(numbers: dict, t: dict, best: str) -> dict:
    def judge(r, g):
        gap = r["referee_free"]["value"] - g["referee_free"]["value"]
        return (gap >= t["mpd_points"] or (gap >= 0 and r["mmd_1"]["high"] < g["mmd_1"]["low"]),
                f"{100 * gap:+.0f} points collision-free, MMD-FK {r['mmd_1']['value']:.3g} vs {g['mmd_1']['value']:.3g}")

    holds, cells = _per_setting(numbers, "path", best, "mpd", judge)
    return claim(f"ours ({best}) beats MPD-style guidance by >= {100 * t['mpd_points']:.0f} points on referee "
                 "collision-free, or equals it with a smaller MMD-FK to the raw skill (intervals apart)",
                 holds, "; ".join(cells) + ".", short="ours vs MPD guidance", ours="; ".join(cells))


def _clutter_claim(numbers: dict, best: str) -> dict:
    def judge(r, raw):
        return (ci_overlap(r["mmd_1"], raw["mmd_1"]) and r["referee_free"]["value"] >= raw["referee_free"]["value"],
                f"MMD-FK {r['mmd_1']['value']:.3g} vs floor {raw['mmd_1']['value']:.3g}, collision-free "
                f"{r['referee_free']['value']:.0%}")

    holds, cells = _per_setting(numbers, "clutter", best, "raw", judge)
    return claim(f"on clutter scenes ours ({best}) stays inside the noise floor's MMD-FK interval and collision-free",
                 holds, "; ".join(cells) + "." if cells else "no clutter scenes.",
                 short="clutter: the skill unchanged", ours="; ".join(cells))


def _ompl_claim(numbers: dict, best: str) -> dict:
    def judge(r, p):
        gap = r["referee_free"]["value"] - p["referee_free"]["value"]
        better = [r[k]["value"] is not None and p[k]["value"] is not None and r[k]["value"] < p[k]["value"]
                  for k in ("jerk_ratio", "duration_ratio", "mmd_1")]
        cell = (f"{100 * gap:+.0f} points collision-free; jerk ratio {r['jerk_ratio']['value']:.3g} vs "
                f"{p['jerk_ratio']['value']:.3g}, duration ratio {r['duration_ratio']['value']:.3g} vs "
                f"{p['duration_ratio']['value']:.3g}, MMD-FK {r['mmd_1']['value']:.3g} vs {p['mmd_1']['value']:.3g}"
                if all(p[k]["value"] is not None for k in ("jerk_ratio", "duration_ratio")) else f"{100 * gap:+.0f} points")
        return gap >= -0.05 and all(better), cell

    holds, cells = _per_setting(numbers, "path", best, "ompl", judge)
    return claim(f"ours ({best}) is within 5 points of OMPL RRT-Connect on referee collision-free and better on "
                 "jerk ratio, duration ratio and MMD-FK to the raw skill", holds,
                 "; ".join(cells) + "." if cells else "OMPL attempted fewer than 2 scenes of a setting (the raw final "
                 "state, its goal, collides in the others).", short="ours vs OMPL", ours="; ".join(cells))


def obstacle_claims(numbers: dict, config: dict, best: str | None) -> list[dict]:
    """The targets of the obstacle study for the better of our methods ``best`` (None: no scenes at all)."""
    if best is None:
        return [claim("the obstacle study has scenes to judge", False, "no path scene was kept in any setting.",
                      short="obstacle scenes", ours="no path scenes")]
    t = config["targets"]
    return [_targets_claim(numbers, t, best), _ratio_claim(numbers, t, best), _seconds_claim(numbers, t, best),
            _mpd_claim(numbers, t, best), _clutter_claim(numbers, best), _ompl_claim(numbers, best)]
