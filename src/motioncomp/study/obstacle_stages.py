"""The obstacle study's stages: one per setting and scene family (scenes, every method's samples, judgements),
one per setting joining its families, and its physics videos in the scenes (see :mod:`motioncomp.study.experiments.obstacles`)."""

from __future__ import annotations

import numpy as np

from motioncomp.runtime.files import read_json
from motioncomp.study.cache import Stage, StageContext
from motioncomp.study.layout import Q0_FILE
from motioncomp.study.obstacle_runs import CLUTTER_METHODS, FAMILY_METHODS, METHODS, SETTINGS
from motioncomp.study.stagecode import code_hash

NAME = "obstacles"
RUN_CODE = ("motioncomp.study.obstacle_runs", "motioncomp.constraints", "motioncomp.scene", "motioncomp.execution",
            "motioncomp.metrics.obstacles", "motioncomp.sampling")
VIDEO_METHODS = ("raw", "ours ula")


def family_plan(p) -> list[tuple[str, int, tuple[str, ...]]]:
    """``(family, scenes, methods)`` of every scene family a setting runs under preset ``p``, in the report's order."""
    plan = [("path", p.obstacle_scenes, METHODS), ("clutter", p.clutter_scenes, CLUTTER_METHODS)]
    return plan + [(fam, p.family_scenes, FAMILY_METHODS) for fam in ("shelf", "field", "wall") if p.family_scenes]


def _family_stage(study, setting: str, k: int, family: str, n: int, names: tuple[str, ...]) -> str:
    """The stage of one family of one setting: its scenes, every method's samples and the judgements."""
    p = study.preset
    specs, weights, tol, mode = SETTINGS[setting]
    q0, runs = study.initial_states(), [study.policy(s) for s in specs]
    cfg = {"setting": setting, "family": family, "specs": list(specs), "weights": list(weights), "mode": mode,
           "tolerance": tol, "scenes": n, "methods": list(names), "draws": p.obstacle_draws,
           "steps": p.levels("obstacles"), "ula": dict(p.ula), "seed": study.seed(NAME, setting) + k,
           "code": code_hash(*RUN_CODE)}

    def run(ctx: StageContext) -> dict:
        from motioncomp.study import obstacle_runs as o

        prior = o.load_prior([ctx.path(r) for r in runs], weights, mode)
        starts = np.load(ctx.path(q0) / Q0_FILE)
        result = o.run_setting(prior, starts, family, n, cfg["draws"], cfg["seed"], cfg["steps"], cfg["ula"], tol,
                               names)
        return {"scenes": o.save_setting(ctx.dir, {family: result})}

    # the cost hint starts the biggest families first when stages run side by side (study.scheduler)
    return study.pipeline.add(Stage(f"{NAME}/{setting}-{family}", f"obstacle study {setting} ({family})", cfg, run,
                                    deps=(q0, *runs), meta={"cost": n * len(names)}))


def setting_stage(study, setting: str) -> str:
    """The stage of one setting of a :class:`~motioncomp.study.plan.Study`: ``scenes.json``, ``q.npz``,
    ``judged.json`` of all its families, joined from one stage a family (so the families run side by side)."""
    fams = [_family_stage(study, setting, k, fam, n, names) for k, (fam, n, names) in enumerate(family_plan(study.preset))]
    cfg = {"setting": setting, "code": code_hash("motioncomp.study.obstacle_runs")}

    def run(ctx: StageContext) -> dict:
        from motioncomp.study import obstacle_runs as o

        return {"scenes": o.join_settings(ctx.dir, [ctx.path(f) for f in fams])}

    return study.pipeline.add(Stage(f"{NAME}/{setting}", f"obstacle study {setting}", cfg, run, deps=tuple(fams)))


def video_stage(study, setting: str, key: str, k: int) -> str:
    """A physics video of path scene ``k`` of the setting stage ``key``: the raw skill and ours (ula), obstacles drawn."""
    p = study.preset
    cfg = {"setting": setting, "scene": k, "size": list(p.video_size), "code": code_hash("motioncomp.viz",
                                                                                        "motioncomp.execution")}
    file = f"{setting}_scene{k}_physics.mp4"

    def run(ctx: StageContext) -> dict:
        from motioncomp.execution.execute import execute_trajectories
        from motioncomp.scene.files import scene_from_dict
        from motioncomp.viz.physics_video import stream_labels, write_physics_video

        scenes = read_json(ctx.path(key) / "scenes.json")["path"]["scenes"]
        if len(scenes) <= k:
            return {"file": None, "tiles": []}
        scene = scene_from_dict(scenes[k])
        q = np.load(ctx.path(key) / "q.npz")
        names = list(VIDEO_METHODS)
        paths = np.stack([q[f"path/{n}"][k] for n in names])
        res = execute_trajectories(paths, scene=scene, max_duration_s=10.0)
        w, h = p.video_size
        write_physics_video(ctx.dir / file, res.q_sim, res.length, res.dt, count=len(paths), width=w, height=h,
                            max_seconds=10.0, labels=stream_labels(res.length, res.dt, names), scene=scene,
                            collided=res.records["obstacle_collision"])  # held at first contact, marked
        return {"file": ctx.rel(ctx.dir / file), "tiles": names}

    return study.pipeline.add(Stage(f"videos/{NAME}/{setting}-{k}", f"physics video {NAME} {setting} scene {k}",
                                    cfg, run, deps=(key,)))


