"""One setting of the obstacle study: raw draws, generated scenes, every method's samples, and per-scene judgements.

The raw skill is drawn ``draws`` times from each candidate start (ddpm); scenes come from
:func:`motioncomp.scene.generate.scene_set`; draw 0 is method (a), draw 1 the reference the MMD-FK compares with
(so (a) against it is the noise floor), and the median end point of all draws is the task's target. Each
method's first sample per scene is judged by the referee (:mod:`motioncomp.execution.referee`), in physics in
the scene (``execute --scene``), for task success, clearance, jerk and time-optimal duration.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from motioncomp.constraints import methods as m
from motioncomp.execution.execute import execute_trajectories
from motioncomp.execution.referee import referee, referee_stream
from motioncomp.metrics.obstacles import task_success, task_targets
from motioncomp.metrics.smoothness import trajectory_jerk
from motioncomp.robot.kinematics import default_fk
from motioncomp.scene.collide import SceneChecker
from motioncomp.scene.sets import scene_set
from motioncomp.scene.shapes import Scene

SETTINGS = {"reach": (("reach+x",), (1.0,), 0.02, "blend"), "spiral": (("reach+x", "circle-yz"), (0.5, 0.5), 0.03, "blend"),
            "product": (("reach+x|reach+y", "reach+x|reach-y"), (1.0, 1.0), 0.02, "product")}  # Table I's A·B
# Guided methods pin their end at the scene's joint goal (the draws' median final state) unless named "unpinned".
METHODS = ("raw", "rejection", "mpd", "ours ddpm", "ours ula", "ours uhmc", "ours smc", "repair", "trajopt", "ompl",
           "mpd unpinned", "ours ula unpinned")
OMPL_SECONDS = 1.0  # planning time per scene
CLUTTER_METHODS = ("raw", "ours ddpm", "ours ula", "ours uhmc", "ours smc")
FAMILY_METHODS = ("raw", "rejection", "mpd", "ours ddpm", "ours ula", "ours uhmc", "repair", "trajopt", "ompl")
FAMILIES = ("path", "shelf", "field", "wall", "clutter")  # path-like ones get obstacles in the way, clutter beside it
SMC_OPTIONS = {"particles": 4}
PHYSICS_CAP_S = 10.0


def load_prior(runs: Sequence[Path], weights: Sequence[float], mode: str = "blend"):
    """The policy (one run) or the composition (``mode`` blend or product) of the policies in ``runs`` at ``weights``."""
    from motioncomp.diffusion.checkpoint import load_policy
    from motioncomp.sampling.composition import Composition

    pols = [load_policy(Path(r)) for r in runs]
    return pols[0] if len(pols) == 1 else Composition(pols, list(weights), mode)


def raw_draws(prior, q0: np.ndarray, draws: int, seed: int, steps: int | None) -> m.MethodRun:
    """``draws`` raw samples per start of q0 (S, 7), as q (S, draws, T, 7) in the returned run."""
    run = m.raw(prior, np.repeat(q0, draws, 0), torch.Generator().manual_seed(seed), steps=steps)
    run.q = run.q.reshape(len(q0), draws, *run.q.shape[1:])
    run.x = run.x.reshape(len(q0), draws, *run.x.shape[1:])
    return run


def _guided(prior, name: str, scenes, q0, draws: m.MethodRun, gen, steps, ula: dict, goals, q_goal) -> m.MethodRun:
    """One of the prior-guided methods (mpd, ours SAMPLER, repair), pinned at q_goal unless named "unpinned"."""
    pinned = not name.endswith(" unpinned")
    pin, target = (q_goal, None) if pinned else (None, goals)
    base = name.removesuffix(" unpinned")
    if base == "mpd":
        return m.mpd_guidance(prior, scenes, q0, gen, goals=target, q_goal=pin)
    if base == "repair":
        return m.repair(prior, draws.x[:, 0], scenes, q0, gen, q_goal=pin, steps=steps)
    sampler = base.split()[1]
    opts = dict(ula) if sampler == "ula" else dict(SMC_OPTIONS) if sampler == "smc" else {}
    return m.constrained(prior, scenes, q0, gen, sampler, steps, opts, goals=target, q_goal=pin)


def run_methods(prior, scenes: list[Scene], q0: np.ndarray, draws: m.MethodRun, names: Sequence[str], seed: int,
                steps: int | None, ula: dict, goals: np.ndarray | None = None,
                q_goal: np.ndarray | None = None) -> dict[str, m.MethodRun]:
    """Each named method's samples at the scenes' starts q0 (N, 7); ``draws`` the raw draws at those starts;
    ``goals`` (N, 3) the end-effector goals the unpinned guided methods add to their cost; ``q_goal`` (N, 7) the
    joint goals the pinned ones (and trajopt and ompl) end at (default: the draws' median final state)."""
    gen = lambda k: torch.Generator().manual_seed(seed + k)  # noqa: E731
    q_goal = np.median(draws.q[:, :, -1], axis=1) if q_goal is None else q_goal
    timed = m.raw(prior, q0, gen(-1), steps=steps)  # the raw skill's cost at the methods' batch size
    out = {"raw": m.MethodRun(draws.q[:, 0], timed.seconds, timed.eps_evals, 0.0, draws.x[:, 0])}
    for k, name in enumerate(names):
        if name == "rejection":
            q, _ = m.rejection(draws.q, scenes)
            out[name] = m.MethodRun(q, timed.seconds * draws.q.shape[1], timed.eps_evals * draws.q.shape[1], 0.0)
        elif name == "ompl":
            from motioncomp.constraints.planner import rrt_connect

            ends = draws.q[:, 0].copy()
            ends[:, -1] = q_goal  # plan to the same joint goal the pinned methods end at
            q, seconds, skipped, failed = rrt_connect(scenes, ends, OMPL_SECONDS, seed)
            out[name] = m.MethodRun(q, seconds, 0.0, 0.0, skipped=skipped, failed=failed)
        elif name == "trajopt":
            rep = m.policies_of(prior)[0].representation
            out[name] = m.trajectory_optimisation(rep, draws.x[:, 0], scenes, q0, q_goal=q_goal)
        else:
            out[name] = _guided(prior, name, scenes, q0, draws, gen(k), steps, ula, goals, q_goal)
    return out


def _physics(paths: np.ndarray, scene: Scene) -> list[tuple[bool, bool, float, str]]:
    """(referee collision-free, executed without obstacle contact, duration, reasons) of each path (M, T, 7) in one
    scene: one physics model and one referee model for all of them."""
    res = execute_trajectories(paths, scene=scene, max_duration_s=PHYSICS_CAP_S)
    checker, rec, out = SceneChecker(scene), res.records, []
    for k, path in enumerate(paths):
        n = int(res.length[k])
        timed = np.isfinite(rec["duration"][k]) and n > 1  # simulated: its command stream is the referee's
        verdict = referee_stream(scene, res.q_cmd[k, :n], checker=checker) if timed else referee(scene, path,
                                                                                                  checker=checker)
        duration = float(rec["duration"][k]) if timed else verdict["duration_s"]  # without the settle hold
        out.append((bool(verdict["collision_free"]), bool(rec["executable"][k]) and not bool(rec["obstacle_collision"][k]),
                    duration, str(rec["reasons"][k])))
    return out


def judge(runs: dict[str, np.ndarray], scenes: list[Scene], targets: np.ndarray, tolerance: float) -> dict[str, dict]:
    """Per method of ``runs`` (name -> paths (N, T, 7), one per scene) and scene: referee collision-free, physics
    executable without obstacle contact, task success, end-point error (mm), minimum clearance (m, arm spheres, every
    state), jerk and duration (the referee's timed stream). Each scene's models are built once for every method."""
    from motioncomp.constraints.sceneset import SceneSetCost
    from motioncomp.metrics.obstacles import end_points

    names = list(runs)
    verdicts = [_physics(np.stack([runs[m][i] for m in names]), s) for i, s in enumerate(scenes)]
    out = {}
    for k, name in enumerate(names):
        q = runs[name]
        free, execd, duration, reasons = (list(v) for v in zip(*[per[k] for per in verdicts]))
        clear = SceneSetCost(scenes, q[:, 0], states=None).distances(torch.as_tensor(q)).flatten(1).min(1).values
        out[name] = {"referee_free": free, "physics_ok": execd,
                     "task_success": task_success(q, targets, tolerance).tolist(), "min_clearance": clear.tolist(),
                     "end_error_mm": (1000.0 * np.linalg.norm(end_points(q) - targets, axis=1)).tolist(),
                     "jerk": trajectory_jerk(q).tolist(), "duration": duration,
                     "obstacles": [len(s.obstacles) for s in scenes], "physics_reasons": reasons}
    return out


def ee_paths(q: np.ndarray) -> np.ndarray:
    """End-effector paths (..., T, 3) of joint trajectories (..., T, 7)."""
    return default_fk().ee(q)


def run_setting(prior, q0: np.ndarray, family: str, n_scenes: int, draws: int, seed: int, steps: int | None,
                ula: dict, tolerance: float, names: Sequence[str],
                goal: bool = True) -> tuple[list[Scene], np.ndarray, dict, dict]:
    """Scenes, their start indices into q0, each method's run and per-scene judgements for one family; with
    ``goal`` the unpinned guided methods also pull the hand to the task's target (the draws' median end point).
    The judgements carry ``candidates``: how many candidate scenes each kept scene cost."""
    d = raw_draws(prior, q0, draws, seed, steps)
    candidates: list[int] = []
    starts, scenes = scene_set(d.q, ee_paths(d.q), family, n_scenes, seed, candidates=candidates)
    idx = np.array(starts, dtype=int)
    if not scenes:
        return [], idx, {}, {}
    sub = m.MethodRun(d.q[idx], d.seconds * len(idx) / len(q0), d.eps_evals, 0.0, d.x[idx])
    targets = task_targets(sub.q)
    runs = run_methods(prior, scenes, q0[idx], sub, [n for n in names if n != "raw"], seed + 1, steps, ula,
                       targets if goal else None)
    judged = judge({name: r.q for name, r in runs.items()}, scenes, targets, tolerance)
    for name, r in runs.items():
        if r.skipped is not None:  # scenes a method does not attempt count in none of its measures
            judged[name] = {k: [None if skip else v for v, skip in zip(vals, r.skipped)] if k != "obstacles" else vals
                            for k, vals in judged[name].items()}
            judged[name]["planner_failed"] = [bool(f) for f in r.failed]
    # Scenes where most of the raw draws' final poses touch an obstacle: the raw end point is not reachable
    # collision-free there, so task success (judged against it) is out of reach for any collision-free method.
    blocked = [bool(SceneChecker(s).collides(dq[:, -1:]).mean() >= 0.5) for s, dq in zip(scenes, sub.q)]
    for j in judged.values():
        j["end_blocked"], j["candidates"] = blocked, candidates
    ref = sub.q[:, 1]
    return scenes, idx, runs, {"judged": judged, "reference": ref, "targets": targets}


def save_setting(out: Path, families: dict[str, tuple]) -> dict:
    """Write each family's scenes (``scenes.json``: starts and scene files), samples (``q.npz``: per method, plus
    the reference draw) and judgements (``judged.json``: per method, with seconds and evaluations per sample)."""
    from motioncomp.scene.files import scene_to_dict

    scenes, arrays, judged = {}, {}, {}
    for fam, (sc, idx, runs, res) in families.items():
        scenes[fam] = {"starts": [int(i) for i in idx], "scenes": [scene_to_dict(s) for s in sc]}
        if not sc:
            continue
        arrays.update({f"{fam}/{k}": r.q for k, r in runs.items()} | {f"{fam}/reference": res["reference"]})
        judged[fam] = {k: {**res["judged"][k], "seconds": r.seconds / len(sc), "eps_evals": r.eps_evals,
                           "guidance_step_rad": r.guidance_step,
                           "cost_evals": r.cost_evals} for k, r in runs.items()}
    return _write_setting(out, scenes, judged, arrays)


def join_settings(out: Path, dirs: Sequence[Path]) -> dict:
    """Join the files :func:`save_setting` wrote into each of ``dirs`` (one family each) into ``out``, in order."""
    from motioncomp.runtime.files import read_json

    scenes, judged, arrays = {}, {}, {}
    for d in dirs:
        scenes.update(read_json(Path(d) / "scenes.json"))
        judged.update(read_json(Path(d) / "judged.json"))
        with np.load(Path(d) / "q.npz") as q:
            arrays.update({k: q[k] for k in q.files})
    return _write_setting(out, scenes, judged, arrays)


def _write_setting(out: Path, scenes: dict, judged: dict, arrays: dict) -> dict:
    import io

    from motioncomp.runtime.files import atomic_write_bytes, atomic_write_json

    atomic_write_json(out / "scenes.json", scenes)
    atomic_write_json(out / "judged.json", judged)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(out / "q.npz", buf.getvalue())
    return {fam: len(v["scenes"]) for fam, v in scenes.items()}
