"""The explorer's engine: a composition request in; composed samples, each parent's samples and the command out.

This is the one module of ``motioncomp.explore`` that calls into the rest of the library (policy
loading, composition, sampling, initial states, FR3 model, saving), so that it needs no GUI and
can be tested on its own. Sampling is :func:`motioncomp.commands.workflows.sample_composition`, the same
call ``motioncomp compose`` makes, with the policies kept loaded, so the command that
:meth:`Engine.command` prints reproduces the samples on screen exactly.
"""

from __future__ import annotations

import io
import shlex
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from motioncomp.commands.scenes import ConstraintRequest, constrained
from motioncomp.commands.workflows import sample_composition
from motioncomp.diffusion.checkpoint import load_policy
from motioncomp.explore.checks import (  # noqa: F401 (paths_digest, clearance_of re-exported)
    clearance_of, executability, goal_error_of, paths_digest)
from motioncomp.explore.goal import goal_arguments
from motioncomp.robot.fr3 import DOF, home_qpos, joint_limits, load_fr3  # noqa: F401 (re-exported for scene/app)
from motioncomp.runtime.device import resolve_device
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_bytes
from motioncomp.runtime.precision import resolve_precision
from motioncomp.sampling.composition import MODES, Composition
from motioncomp.sampling.obs import resolve_obs
from motioncomp.sampling.registry import SAMPLERS, supported_samplers
from motioncomp.scene import save_scene
from motioncomp.trajectories import TrajectorySet

START_KINDS = ("home", "random", "dataset", "joints")


@dataclass(frozen=True)
class Start:
    """How the initial states q0 are chosen: ``home``, ``random`` (start distribution), ``dataset`` or ``joints``."""

    kind: str = "home"
    dataset: str | None = None  # a dataset directory, for kind "dataset" (its held-out demonstrations)
    joints: tuple[float, ...] | None = None  # one q0 (7,) for every sample, for kind "joints"


@dataclass(frozen=True)
class Request:
    """One composition to sample: weights (one per policy), mode, sampler, steps, n, seed, start and the
    constraints (a scene and goal, :class:`~motioncomp.commands.scenes.ConstraintRequest`) it is composed with;
    ``goal_numbers``: the ``--goal`` numbers its goal was parsed from (None: the goal's x,y,z), which the command
    prints."""

    weights: tuple[float, ...]
    mode: str = "blend"
    sampler: str = "ddpm"
    steps: int = 10
    n: int = 16
    seed: int = 0
    start: Start = field(default_factory=Start)
    constraints: ConstraintRequest | None = None
    goal_numbers: tuple[float, ...] | None = None


@dataclass
class Result:
    """Composed samples for a request, each policy's own samples (same q0 and noise), timing and checks;
    ``clearance``: each composed sample's smallest clearance (m) to the request's obstacles, when it has any;
    ``goal_error``: how far (m) each composed sample's hand ends from the request's goal, when it has one."""

    request: Request
    composed: TrajectorySet
    parents: list[TrajectorySet]
    seconds: float
    digest: str
    executability: dict
    clearance: np.ndarray | None = None
    goal_error: np.ndarray | None = None


class Engine:
    """The loaded policies of ``runs`` and everything the explorer asks of them."""

    def __init__(self, runs: list[Path], device: str = "cpu", precision: str = "auto"):
        self.runs = [Path(r) for r in runs]
        if not self.runs:
            raise MotioncompError("explore needs at least one run directory")
        self.device = device
        self.precision = resolve_precision(precision, device)  # resolved once: every request uses the same
        dev = resolve_device(device)  # a one-line error for a device this machine lacks, as compose gives
        self.policies = [load_policy(r, dev) for r in self.runs]
        self.samplers: tuple[str, ...] = ()  # what the menu offers: every registered sampler the policies support
        self.samplers = supported_samplers(self.check(Request(weights=(1.0,) * len(self.runs))))
        metas = [p.config.get("dataset", {}) for p in self.policies]
        self.names = [m.get("meta", {}).get("spec") or r.name for m, r in zip(metas, self.runs)]
        self.dataset = metas[0].get("path")
        self.dt = float(metas[0].get("meta", {}).get("dt") or 0.05)
        self.levels = int(self.policies[0].schedule.T)
        self._parents: tuple | None = None  # (key, parents): the last parents, reused while only weights change
        self._q0: tuple | None = None

    def check(self, req: Request) -> Composition:
        """The composition of ``req``; one-line errors for bad weights, mode, sampler, steps or n."""
        if req.mode not in MODES:
            raise MotioncompError(f"unknown composition mode '{req.mode}' (valid: {', '.join(MODES)})")
        if req.sampler not in SAMPLERS:
            raise MotioncompError(f"unknown sampler '{req.sampler}' (valid: {', '.join(SAMPLERS)})")
        if self.samplers and req.sampler not in self.samplers:
            raise MotioncompError(f"{req.sampler} needs energy-parameterised policies (valid here: "
                                  f"{', '.join(self.samplers)})")
        if req.steps <= 0 or req.n <= 0:
            raise MotioncompError(f"steps and n must be > 0, got steps={req.steps}, n={req.n}")
        if req.start.kind not in START_KINDS:
            raise MotioncompError(f"unknown start '{req.start.kind}' (valid: {', '.join(START_KINDS)})")
        return Composition(self.policies, list(req.weights), req.mode, names=[str(r) for r in self.runs])

    def initial_states(self, start: Start, n: int, seed: int) -> np.ndarray:
        """q0 (n, 7): home, n draws of the start distribution, a dataset's held-out starts, or one given q0."""
        key = (start, n, seed)
        if self._q0 is not None and self._q0[0] == key:
            return self._q0[1]
        if start.kind == "home":
            q0 = resolve_obs("home", n, seed)
        elif start.kind == "dataset":
            if not (start.dataset or self.dataset):
                raise MotioncompError("no dataset: type a dataset directory for the 'dataset' start")
            q0 = resolve_obs(f"data:{start.dataset or self.dataset}", n, seed)
        elif start.kind == "random":
            from motioncomp.robot.workspace import random_initial_states

            q0 = random_initial_states(n, np.random.default_rng(seed))
        else:
            q0 = self._given_joints(start.joints, n)
        self._q0 = (key, q0)
        return q0

    def _given_joints(self, joints, n: int) -> np.ndarray:
        q = np.asarray(home_qpos() if joints is None else joints, dtype=np.float64)
        lo, hi = joint_limits()
        if q.shape != (DOF,) or not np.isfinite(q).all() or (q < lo).any() or (q > hi).any():
            raise MotioncompError(f"joint start must be {DOF} finite angles inside the FR3 limits, got {q.tolist()}")
        return np.tile(q, (n, 1))

    def _sample(self, comp: Composition, req: Request, q0: np.ndarray) -> TrajectorySet:
        meta = {"kind": "composition", "weights": list(req.weights), "mode": req.mode, "sampler": req.sampler,
                "steps": req.steps, "seed": req.seed, "n": req.n, "dt": self.dt, "precision": self.precision}
        return sample_composition(comp, q0, torch.Generator().manual_seed(req.seed), meta, sampler=req.sampler,
                                  steps=req.steps, device=self.device, precision=self.precision)

    def parents(self, req: Request, q0: np.ndarray) -> list[TrajectorySet]:
        """Each policy alone (weight 1) with the request's sampler, steps, seed and q0; cached across weight changes."""
        key = (req.sampler, req.steps, req.n, req.seed, req.start, q0.tobytes())
        if self._parents is None or self._parents[0] != key:
            single = [Composition([p], [1.0], "blend", names=[str(r)]) for p, r in zip(self.policies, self.runs)]
            self._parents = (key, [self._sample(c, req, q0) for c in single])
        return self._parents[1]

    def compose(self, req: Request) -> Result:
        """Sample the composition of ``req`` (and its parents, when not cached); seconds covers both."""
        start = time.perf_counter()
        comp = self.check(req)
        q0 = self.initial_states(req.start, req.n, req.seed)
        if req.constraints is not None:  # as compose_policies does: the policies' composition times the constraints
            comp, _ = constrained(comp, comp.denoisers[0], req.constraints, q0, req.seed, req.sampler)
        composed = self._sample(comp, req, q0)
        parents = self.parents(req, q0)
        return Result(req, composed, parents, time.perf_counter() - start, paths_digest(composed),
                      executability(composed, parents), clearance_of(req.constraints, composed.q),
                      goal_error_of(req.constraints, composed.ee))

    def obs_argument(self, req: Request, out: Path) -> str:
        """The ``--obs`` value that reproduces the request's q0: home, data:DIR, or a q0 file saved beside ``out``."""
        if req.start.kind == "home":
            return "home"
        if req.start.kind == "dataset":
            return f"data:{req.start.dataset or self.dataset}"
        return str(Path(out).with_name(Path(out).stem + "_q0.npy"))

    @staticmethod
    def scene_file(req: Request, out: Path) -> Path | None:
        """The scene file written beside ``out`` that the command reads, when the request has obstacles or a table."""
        if req.constraints is None or req.constraints.scene.empty:
            return None
        return Path(out).with_name(Path(out).stem + "_scene.json")

    def constraint_arguments(self, req: Request, out: Path) -> list[str]:
        """The ``--scene``, ``--goal``, ``--end``, ``--self-collision`` and ``--constraint-weight`` arguments of the
        request's constraints."""
        c = req.constraints
        if c is None:
            return []
        scene = self.scene_file(req, out)
        args = [] if scene is None else ["--scene", str(scene)]
        return args + goal_arguments(c, req.goal_numbers) + ["--constraint-weight", repr(float(c.weight))]

    def command(self, req: Request, out: Path) -> str:
        """The exact ``motioncomp compose`` command line that writes this request's samples to ``out`` (with the
        torch threads this process samples with: a CPU's float reductions, so the last bits, depend on them)."""
        argv = ["motioncomp", "compose", *map(str, self.runs), "--out", str(out),
                "--weights", ",".join(repr(float(w)) for w in req.weights), "--mode", req.mode,
                "--sampler", req.sampler, "--steps", str(req.steps), "--n", str(req.n), "--seed", str(req.seed),
                "--obs", self.obs_argument(req, out), "--device", self.device, "--precision", self.precision,
                "--threads", str(torch.get_num_threads()), "--backend", "torch",  # the explorer samples in torch
                *self.constraint_arguments(req, out)]
        return shlex.join(argv)

    def save(self, req: Request, out: Path) -> str:
        """Write the request's samples to ``out`` by running the command's library call; returns the command.

        For random or joint-by-joint starts the q0 file the command reads is written first, as is the scene
        file of a request with obstacles (both removed again if composing fails), so nothing partial is left behind.
        """
        from motioncomp.commands.workflows import compose_to_file

        out = Path(out)
        obs = self.obs_argument(req, out)
        beside = [p for p in (Path(obs) if obs.endswith(".npy") else None, self.scene_file(req, out)) if p]
        if obs.endswith(".npy"):
            buf = io.BytesIO()
            np.save(buf, self.initial_states(req.start, req.n, req.seed))
            atomic_write_bytes(Path(obs), buf.getvalue())
        if (scene := self.scene_file(req, out)) is not None:
            save_scene(scene, req.constraints.scene)
        try:
            compose_to_file(self.runs, out, weights=list(req.weights), mode=req.mode, sampler=req.sampler,
                            n=req.n, obs=obs, seed=req.seed, steps=req.steps, device=self.device,
                            precision=self.precision, constraints=req.constraints)
        except BaseException:
            for p in beside:
                p.unlink(missing_ok=True)
            raise
        return self.command(req, out)
