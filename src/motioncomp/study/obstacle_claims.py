"""The obstacle study's claims (the issue's targets, judged from the numbers) and its report text."""

from __future__ import annotations

from motioncomp.study.claims import ci_overlap, claim

BASELINES = ("mpd", "trajopt", "ompl")  # the pinned MPD-style guidance, trajectory optimisation, RRT-Connect

TEXT = ("Each method's first sample per scene (single-sample success, the strict measure), judged by an independent "
        "referee (MuJoCo's collision meshes at every 1 kHz state of the toppra-timed, jerk-limited command stream; "
        "not the spheres the gradients use), executed in MuJoCo physics in the scene (executable, no obstacle "
        "contact), and for the task: the final end-effector position within the setting's tolerance (reach 2 cm, "
        "spiral 3 cm) of the raw skill's median end point from that start. 'All three' is the conjunction. "
        "Intervals: 95% bootstrap over scenes; jerk and duration ratios are medians over scenes of the method's value "
        "over the raw skill's at the same scene; MMD-FK against a second raw draw at the same starts (the raw row is "
        "the noise floor). Every guided method pins its end at the scene's joint goal, the draws' median final "
        "state (kept clear by the scene generator), as Motion Planning Diffusion conditions on its goal: the last "
        "three B-spline control points are the goal's at every level (docs/obstacles.md). Methods: raw (ddpm), "
        "rejection (first of the draws whose states touch no obstacle), mpd (DDIM 15 steps, the MPD cost's "
        "gradient on the x0 estimate on the last 25% of levels, 4 inner steps, weight 10 on the obstacle term plus "
        "smoothness), ours (the constraint expert of the obstacles composed with the skill under ddpm / ula / uhmc; "
        "smc with 4 particles also twists its weights with the cost), repair (the raw sample noised back to 30% of "
        "the levels and denoised again with the expert, SDEdit), trajopt (gradient descent on the mpd cost over the "
        "raw sample's control points), ompl (RRT-Connect from q0 to the joint goal, 1 s, MuJoCo collision checks, "
        "OMPL's simplification; a scene with no plan keeps the raw path); 'mpd unpinned' and 'ours ula unpinned' "
        "are the ablations without the pin, guided towards the end point instead. MPD counts a scene solved when any "
        "of 100 samples is collision-free; our measure asks the first sample to be collision-free, executable and "
        "on task. Details: docs/obstacles.md.")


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
                 "sample, on every setting", holds, "; ".join(cells) + ".", short="ours: free / executed / task",
                 paper="MPD: 93% (any of 100 samples collision-free)", ours="; ".join(cells))


def _ratio_claim(numbers: dict, t: dict, best: str) -> dict:
    cells, ok = [], []
    for s in numbers["settings"]:
        r = _get(numbers, s, "path", best)
        jerk, dur = (None if r is None else r.get(k, {}).get("value") for k in ("jerk_median_ratio", "duration_median_ratio"))
        if jerk is None or dur is None:
            ok.append(None)
            continue
        ok.append(jerk <= t["jerk"] and dur <= t["duration"])
        cells.append(f"{s}: median jerk ratio {jerk:.2f}, median duration ratio {dur:.2f}")
    return claim(f"ours ({best}): median jerk ratio <= {t['jerk']:g} and median duration ratio <= {t['duration']:g} "
                 "against the raw skill", _verdict(ok), "; ".join(cells) + ".", short="ours: smooth and fast",
                 ours="; ".join(cells))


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


def _baseline_claim(numbers: dict, best: str, base: str) -> dict:
    def judge(r, b):
        ours, theirs = r["success"], b["success"]
        gap = ours["value"] - theirs["value"]
        if ours["low"] > theirs["high"]:
            return True, f"success {ours['value']:.0%} vs {theirs['value']:.0%} (intervals apart)"
        if theirs["low"] > ours["high"]:
            return False, f"{base} wins: success {theirs['value']:.0%} vs {ours['value']:.0%} (intervals apart)"
        closer = r["mmd_100"]["high"] < b["mmd_100"]["low"]
        return (gap >= 0 and closer, f"success {ours['value']:.0%} vs {theirs['value']:.0%} (intervals overlap), "
                f"MMD-FK γ=100 to the raw skill {r['mmd_100']['value']:.3g} vs {b['mmd_100']['value']:.3g}"
                + (" (ours closer, intervals apart)" if closer else " (not apart)"))

    holds, cells = _per_setting(numbers, "path", best, base, judge)
    return claim(f"ours ({best}) is at least as successful as {base} (all three, intervals apart) or, where the "
                 "success intervals overlap, closer to the skill (MMD-FK at γ = 100, intervals apart)", holds,
                 "; ".join(cells) + "." if cells else f"{base} has no numbers on a setting.",
                 short=f"ours vs {base}", ours="; ".join(cells))


def _clutter_claim(numbers: dict, best: str) -> dict:
    def judge(r, raw):
        return (ci_overlap(r["mmd_1"], raw["mmd_1"]) and r["referee_free"]["value"] >= raw["referee_free"]["value"],
                f"MMD-FK {r['mmd_1']['value']:.3g} vs floor {raw['mmd_1']['value']:.3g}, collision-free "
                f"{r['referee_free']['value']:.0%}")

    holds, cells = _per_setting(numbers, "clutter", best, "raw", judge)
    return claim(f"on clutter scenes ours ({best}) stays inside the noise floor's MMD-FK interval and collision-free",
                 holds, "; ".join(cells) + "." if cells else "no clutter scenes.",
                 short="clutter: the skill unchanged", ours="; ".join(cells))


def obstacle_claims(numbers: dict, config: dict, best: str | None) -> list[dict]:
    """The targets of the obstacle study for the better of our methods ``best`` (None: no scenes at all)."""
    if best is None:
        return [claim("the obstacle study has scenes to judge", False, "no path scene was kept in any setting.",
                      short="obstacle scenes", ours="no path scenes")]
    t = config["targets"]
    return [_targets_claim(numbers, t, best), _ratio_claim(numbers, t, best), _seconds_claim(numbers, t, best),
            *[_baseline_claim(numbers, best, b) for b in BASELINES], _clutter_claim(numbers, best)]
