"""The study's video stages: kinematic replays of sampled sets and their physics executions, tiled side by side."""

from __future__ import annotations

import numpy as np

from motioncomp.study import layout
from motioncomp.study.cache import Stage, StageContext
from motioncomp.study.layout import load_set
from motioncomp.study.stagecode import stage_code
PHYSICS_VIDEO_S = 10.0  # physics videos stop here: a jittery sample can take minutes to execute


class VideoStages:
    """Video stages of a :class:`~motioncomp.study.plan.Study` (which provides ``pipeline`` and ``preset``)."""

    def videos(self, exp: str, wanted: dict[str, dict[str, str]]) -> list[str]:
        """:meth:`video` for each (name -> sample keys) in ``wanted``, up to ``preset.videos_per_experiment``."""
        items = list(wanted.items())[: self.preset.videos_per_experiment]
        return [self.video(exp, name, keys) for name, keys in items]

    def video(self, exp: str, name: str, sample_keys: dict[str, str]) -> str:
        """An MP4 tiling the first ``video_samples`` samples of each set in ``sample_keys`` (label -> key)."""
        p = self.preset
        cfg = {"sets": dict(sample_keys), "k": p.video_samples, "size": list(p.video_size), "stride": p.video_stride,
               "code": stage_code("video")}
        file = f"{layout.slug(name)}.mp4"

        def run(ctx: StageContext) -> dict:
            from motioncomp.viz.video import write_video

            parts = [(lab, load_set(ctx, k).q[: p.video_samples]) for lab, k in sample_keys.items()]
            q = np.concatenate([x for _, x in parts])[:, :: p.video_stride]
            w, h = p.video_size
            tiles = [f"{exp} {name} · {lab}" + (f" #{i}" if p.video_samples > 1 else "") for lab, x in parts
                     for i in range(len(x))]
            write_video(ctx.dir / file, q, fps=20.0 / p.video_stride, width=w, height=h, labels=tiles)
            return {"file": ctx.rel(ctx.dir / file), "tiles": tiles}

        return self.pipeline.add(Stage(layout.video_key(exp, name), f"video {exp} {name}", cfg, run,
                                       deps=tuple(sample_keys.values())))

    def physics_video(self, exp: str, sample_keys: dict[str, str]) -> str:
        """An MP4 of the first ``video_samples`` samples of each set run in MuJoCo physics, in real time."""
        p = self.preset
        cfg = {"sets": dict(sample_keys), "k": p.video_samples, "size": list(p.video_size),
               "code": stage_code("physics")}
        file = f"{layout.slug(exp)}_physics.mp4"

        def run(ctx: StageContext) -> dict:
            from motioncomp.execution.execute import execute_trajectories
            from motioncomp.viz.physics_video import stream_labels, write_physics_video

            q = np.concatenate([load_set(ctx, k).q[: p.video_samples] for k in sample_keys.values()])
            result = execute_trajectories(q, max_duration_s=PHYSICS_VIDEO_S)
            w, h = p.video_size
            names = [f"{lab} #{i}" for lab in sample_keys for i in range(p.video_samples)]
            labels = stream_labels(result.length, result.dt, names)
            tiles = [f"{name} (physics)" for name in names]
            write_physics_video(ctx.dir / file, result.q_sim, result.length, result.dt, count=len(q), width=w, height=h,
                                max_seconds=PHYSICS_VIDEO_S, labels=labels)
            return {"file": ctx.rel(ctx.dir / file), "tiles": tiles}

        return self.pipeline.add(Stage(layout.video_key(exp, "physics"), f"physics video {exp}", cfg, run,
                                       deps=tuple(sample_keys.values())))
