"""The study's shared stages: initial states, datasets, policies, ground truths, samples, videos.

:class:`Study` plans them into a :class:`~motioncomp.study.cache.Pipeline`; each experiment
asks it for what it needs (``study.policy("reach+x")``, ``study.samples(...)``) and gets back a
stage key, and stages asked for twice are planned once. Seeds are derived from the preset's seed
and the stage's name (:func:`derive_seed`), so they do not depend on which experiments run, and
each is recorded in its stage's config, beside the hash of the code the stage runs (:data:`CODE`).

Protocol: every policy trains on demonstrations from the generator's random initial states (one
start distribution for all). Compositions are sampled at ``n_eval`` FRESH initial states from
that same distribution (``eval/q0``), and every ground truth is generated from exactly those
states (``generate_demonstrations(spec, q0=...)``), draw 0 and draw 1 with different seeds, so
sample-vs-ground-truth and the noise floor (draw 0 vs draw 1) are both *paired* comparisons.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field
from types import ModuleType
from typing import Sequence

import numpy as np

from motioncomp.runtime.precision import resolve_precision
from motioncomp.study import layout
from motioncomp.study.cache import Pipeline, Stage, StageContext
from motioncomp.study.evaluate import evaluate, evaluation_code
from motioncomp.study.layout import Q0_FILE, Q0_KEY, SET_FILE
from motioncomp.study.presets import ReproducePreset
from motioncomp.study.stagecode import CODE, stage_code  # noqa: F401 (CODE: re-exported)
from motioncomp.study.videos import VideoStages
from motioncomp.trajectories import save_trajectories


@dataclass(frozen=True)
class Evaluation:
    """What an experiment's evaluation reads: its settings, the trajectory-set stages by name, its videos,
    and further stages it reads by itself (``ctx.path(key)``)."""

    config: dict
    sets: dict[str, str] = field(default_factory=dict)
    videos: Sequence[str] = ()
    extra: Sequence[str] = ()


def derive_seed(base: int, *parts: str) -> int:
    """A seed for the named stage: ``base * 1_000_003 + crc32(name)``, stable across runs and plans."""
    return (int(base) * 1_000_003 + zlib.crc32("/".join(parts).encode())) % 2**31


class Study(VideoStages):
    """Plans the shared stages for one preset into ``pipeline`` (videos: :class:`~motioncomp.study.videos.VideoStages`)."""

    def __init__(self, pipeline: Pipeline, preset: ReproducePreset, device: str = "cpu", precision: str = "auto"):
        self.pipeline, self.preset, self.device = pipeline, preset, device
        self.precision = resolve_precision(precision, device)  # the sampling stages' networks (fp32 or bf16)

    def seed(self, *parts: str) -> int:
        """The seed of the stage named by ``parts`` (see :func:`derive_seed`)."""
        return derive_seed(self.preset.seed, *parts)

    # -- initial states, data, policies ----------------------------------------------------------
    def initial_states(self) -> str:
        """``n_eval`` fresh initial states from the shared start distribution (``q0.npy``)."""
        n, seed = self.preset.n_eval, self.seed("eval-q0")

        def run(ctx: StageContext) -> dict:
            import io

            from motioncomp.robot.workspace import random_initial_states
            from motioncomp.runtime.files import atomic_write_bytes

            buf = io.BytesIO()
            np.save(buf, random_initial_states(n, np.random.default_rng(seed)))
            atomic_write_bytes(ctx.dir / Q0_FILE, buf.getvalue())
            return {"n": n, "seed": seed}

        cfg = {"n": n, "seed": seed, "code": stage_code("data")}
        return self.pipeline.add(Stage(Q0_KEY, f"draw {n} held-out initial states", cfg, run))

    def dataset(self, spec: str) -> str:
        """The training demonstrations of ``spec`` (a dataset dir), from random initial states."""
        p = self.preset
        cfg = {"spec": spec, "n": p.n_demos, "seed": self.seed("data", spec), "code": stage_code("data")}

        def run(ctx: StageContext) -> dict:
            from motioncomp.data.generate import generate_demonstrations

            ts = generate_demonstrations(spec, cfg["n"], seed=cfg["seed"], progress=ctx.progress, workers=p.gen_workers)
            save_trajectories(ctx.dir, ts)
            return {"n": len(ts), "seed": cfg["seed"], "rejection_rate": ts.meta["rejections"]["rate"],
                    "tracking_error_max_m": ts.meta["tracking_error_m"]["max"]}

        return self.pipeline.add(Stage(layout.dataset_key(spec), f"generate {spec}", cfg, run))

    def policy(self, spec: str) -> str:
        """A policy (run dir) trained on :meth:`dataset` of ``spec``; training resumes after interruption."""
        import dataclasses

        from motioncomp.diffusion.train import TrainConfig
        from motioncomp.diffusion.train_presets import get_train_preset as get_preset

        p = self.preset
        data = self.dataset(spec)
        tc = TrainConfig(preset=p.model_preset, steps=p.train_steps, batch_size=p.batch_size,
                         seed=self.seed("train", spec))
        cfg = {k: v for k, v in tc.to_dict().items() if k not in ("device", "threads")}
        cfg["model_preset"] = dataclasses.asdict(get_preset(p.model_preset))  # sizes, not just the name
        cfg["code"] = stage_code("train")

        def run(ctx: StageContext) -> dict:
            from motioncomp.diffusion.checkpoint import CONFIG_FILE, STATE_FILE
            from motioncomp.diffusion.train import train_policy

            resume = ctx.resume and (ctx.dir / STATE_FILE).is_file() and (ctx.dir / CONFIG_FILE).is_file()
            # not resuming, a kill between the first state and its weights may have left a state alone: start over
            out = train_policy(ctx.path(data), ctx.dir, dataclasses.replace(tc, device=self.device),
                               resume=resume, overwrite=not resume, progress=ctx.progress)
            return {k: out[k] for k in ("step", "loss", "val_loss", "seconds", "samples_per_s")} | {"seed": tc.seed}

        return self.pipeline.add(Stage(layout.policy_key(spec), f"train {spec}", cfg, run, deps=(data,),
                                       resumable=True, meta={"spec": spec}))

    # -- ground truths and samples at the held-out initial states -----------------------------------
    def ground_truth(self, spec: str, draw: int = 0) -> str:
        """Demonstrations of ``spec`` generated from exactly the held-out initial states (draw 0 or 1)."""
        q0 = self.initial_states()
        cfg = {"spec": spec, "draw": draw, "seed": self.seed("gt", spec, str(draw)), "code": stage_code("data")}

        def run(ctx: StageContext) -> dict:
            from motioncomp.data.generate import generate_demonstrations

            q = np.load(ctx.path(q0) / Q0_FILE)
            ts = generate_demonstrations(spec, q0=q, seed=cfg["seed"], progress=ctx.progress,
                                         workers=self.preset.gen_workers)
            save_trajectories(ctx.dir / SET_FILE, ts)
            return {"n": len(ts), "seed": cfg["seed"], "rejection_rate": ts.meta["rejections"]["rate"]}

        return self.pipeline.add(Stage(layout.ground_truth_key(spec, draw), f"ground truth {spec} (draw {draw})", cfg,
                                       run, deps=(q0,)))

    def samples(self, name: str, specs: Sequence[str], weights: Sequence[float], mode: str, sampler: str,
                part: str = "tables") -> str:
        """Samples at the held-out initial states from the composition of the policies of ``specs``.

        ``sampler`` is a registered sampler (:data:`~motioncomp.sampling.registry.SAMPLERS`; ula takes the
        preset's options) or ``interpolate-config`` (the joint-space baseline, which averages independent
        ddpm samples and needs ``mode="blend"``). One policy with weight 1 is
        that policy's own samples. ``name`` names the output directory; ``part`` picks the preset's levels
        (:meth:`~motioncomp.study.presets.ReproducePreset.levels`), and levels other than the tables' name a
        stage of their own.
        """
        p = self.preset
        steps, seed = p.levels(part), self.seed("samples", name, sampler)  # the seed of the name, at any levels
        if steps != p.levels("tables"):
            name = f"{name} {steps or 'all'} levels"
        q0 = self.initial_states()
        runs = [self.policy(s) for s in specs]
        options = dict(p.ula) if sampler == "ula" else {}
        cfg = {"specs": list(specs), "weights": [float(w) for w in weights], "mode": mode, "sampler": sampler,
               "steps": steps, "ula": options, "n": p.n_eval, "seed": seed,
               "code": stage_code("sample")}
        if self.precision != "fp32":  # so fp32 stages keep the configs, and cache keys, they had before bf16 existed
            cfg["precision"] = self.precision

        def run(ctx: StageContext) -> dict:
            from motioncomp.commands.workflows import compose_policies

            ts = compose_policies([ctx.path(r) for r in runs], cfg["weights"], mode=mode, sampler=sampler,
                                  n=cfg["n"], obs=str(ctx.path(q0) / Q0_FILE), seed=cfg["seed"], steps=cfg["steps"],
                                  options=options, device=self.device, progress=ctx.progress,
                                  precision=self.precision)
            ts.meta["specs"] = list(specs)
            save_trajectories(ctx.dir / SET_FILE, ts)
            return {"n": len(ts), "seed": cfg["seed"], "precision": self.precision}

        label = f"{'sample' if sampler != 'interpolate-config' else 'baseline'} {name} ({sampler})"
        return self.pipeline.add(Stage(layout.samples_key(name, sampler), label, cfg, run, deps=(q0, *runs)))

    def interpolate(self, name: str, specs: Sequence[str], weights: Sequence[float]) -> str:
        """The ``interpolate-config`` baseline at the held-out initial states (see :meth:`samples`)."""
        return self.samples(name, specs, weights, "blend", "interpolate-config")

    # -- an experiment's evaluation ------------------------------------------------------------------
    def result(self, exp: str, module: ModuleType, evaluation: Evaluation) -> str:
        """The stage that evaluates experiment ``exp`` into ``results/<exp>/result.json`` (plus figures).

        ``module`` is the experiment's module (its ``measure``, ``claims``, ``report`` and
        ``figures``; see :func:`motioncomp.study.evaluate.evaluate`).
        """
        ev = evaluation
        cfg = {**ev.config, "sets": dict(ev.sets), "videos": list(ev.videos), "code": evaluation_code(module)}

        def run(ctx: StageContext) -> dict:
            return evaluate(ctx, module, ev.config, ev.sets, ev.videos)

        deps = tuple(dict.fromkeys([*ev.sets.values(), *ev.videos, *ev.extra]))
        return self.pipeline.add(Stage(layout.result_key(exp), f"evaluate {exp}", cfg, run, deps=deps))
