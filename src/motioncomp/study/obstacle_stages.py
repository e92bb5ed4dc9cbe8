"""The obstacle study's stages: one per setting (scenes, every method's samples, judgements) and its physics
videos in the scenes (see :mod:`motioncomp.study.experiments.obstacles`)."""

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


def setting_stage(study, setting: str) -> str:
    """The stage of one setting of a :class:`~motioncomp.study.plan.Study`: ``scenes.json``, ``q.npz``, ``judged.json``."""
    p = study.preset
    specs, weights, tol, mode = SETTINGS[setting]
    q0, runs = study.initial_states(), [study.policy(s) for s in specs]
    cfg = {"setting": setting, "specs": list(specs), "weights": list(weights), "mode": mode, "tolerance": tol,
           "scenes": p.obstacle_scenes, "families": p.family_scenes, "clutter": p.clutter_scenes,
           "draws": p.obstacle_draws,
           "steps": p.sampling_steps, "ula": dict(p.ula), "seed": study.seed(NAME, setting),
           "code": code_hash(*RUN_CODE)}

    def run(ctx: StageContext) -> dict:
        from motioncomp.study import obstacle_runs as o

        prior = o.load_prior([ctx.path(r) for r in runs], weights, mode)
        starts = np.load(ctx.path(q0) / Q0_FILE)
        fams = {}
        plan = [("path", cfg["scenes"], METHODS), ("clutter", cfg["clutter"], CLUTTER_METHODS)]
        plan += [(fam, cfg["families"], FAMILY_METHODS) for fam in ("shelf", "field", "wall") if cfg["families"]]
        for k, (fam, n, names) in enumerate(plan):
            fams[fam] = o.run_setting(prior, starts, fam, n, cfg["draws"], cfg["seed"] + k, cfg["steps"], cfg["ula"],
                                      tol, names)
        return {"scenes": o.save_setting(ctx.dir, fams)}

    return study.pipeline.add(Stage(f"{NAME}/{setting}", f"obstacle study {setting}", cfg, run,
                                    deps=(q0, *runs)))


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


