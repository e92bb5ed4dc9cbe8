"""Benchmarks of sampling and composition: trajectories/s, per-evaluation cost of a composition, step overhead.

Policies are DiT1D models of a preset with seeded random weights (the speed of a network does
not depend on what it learned), wrapped in :class:`~motioncomp.diffusion.policy.Policy`, in the
representation new checkpoints get (``DEFAULT_KIND``) unless told otherwise.
"""

from __future__ import annotations

import statistics
from typing import Callable

import torch

from motioncomp.bench.common import interleaved_times, machine_info, median_time
from motioncomp.diffusion.representation import DEFAULT_KIND, KIND
from motioncomp.diffusion.schedule import Schedule
from motioncomp.sampling.composition import Composition
from motioncomp.sampling.samplers import sample


def random_policies(k: int, preset: str = "cpu", horizon: int = 64, device: str = "cpu", seed: int = 0,
                    kind: str = KIND) -> list:
    """``k`` policies of one architecture with different seeded random (non-zero) weights, for trajectories of
    ``horizon`` steps in representation ``kind`` (as ``train --representation``; the network sees its rows)."""
    from motioncomp.diffusion.policy import Policy
    from motioncomp.diffusion.representation import Representation
    from motioncomp.model.dit import DiT1D
    from motioncomp.model.presets import get_model_preset

    rep = Representation.for_robot(kind=kind, horizon=horizon)
    out = []
    for i in range(k):
        gen = torch.Generator().manual_seed(seed + i)
        model = DiT1D(get_model_preset(preset).model_config(rep.rows(horizon), rep.dof))
        with torch.no_grad():
            for p in model.parameters():  # adaLN-Zero starts at exactly zero output; make every layer matter
                p.add_(0.05 * torch.randn(p.shape, generator=gen))
        out.append(Policy(model, Schedule(), rep, {"robot": "fr3", "preset": preset}, device))
    return out


def _timed(fn: Callable[[], object], repeats: int, warmup: Callable[[], object] | None = None) -> float:
    """Median seconds of ``repeats`` calls of ``fn`` after one ``warmup`` call (default: ``fn``)."""
    return median_time(fn, repeats=repeats, warmup=warmup or 1)["median_s"]


def bench_eval_cost(n: int = 100, preset: str = "cpu", horizon: int = 64, device: str = "cpu",
                    repeats: int = 15, kind: str = DEFAULT_KIND) -> dict:
    """Cost of one composed ε-evaluation of N = 2, 3 experts as a ratio to N x one policy's ``eps``: ``models`` (the
    default: model calls with cached cond), ``vmap`` (stacked weights) and ``loop`` (each policy's ``eps``).

    The candidates are timed in turn within each repeat (interleaved), so drifting load on shared
    cores hits all of them alike; medians over the repeats.
    """
    policies = random_policies(3, preset, horizon, device, kind=kind)
    x = torch.randn(n, *policies[0].event_shape, device=device)
    t = torch.full((n,), 50, dtype=torch.long, device=device)
    obs = torch.zeros(n, 7, device=device)
    fns = {"single": lambda: policies[0].eps(x, t, obs)}
    for k in (2, 3):
        for batching in ("models", "vmap", "loop"):
            comp = Composition(policies[:k], [1.0] * k, "product", batching=batching)
            fns[f"N{k}_{batching}"] = lambda comp=comp: comp.eps(x, t, obs)
    with torch.inference_mode():
        for fn in fns.values():  # warm-up
            fn()
        times = interleaved_times(fns, repeats)
    one = statistics.median(times["single"])
    rows: dict = {"n": n, "single_ms": 1e3 * one}
    for name, ts in times.items():
        if name != "single":
            k = int(name[1])
            rows[f"{name}_ms"] = 1e3 * statistics.median(ts)
            rows[f"{name}_ratio"] = statistics.median(ts) / (k * one)  # target <= 1.15
    return rows


def bench_step_overhead(n: int = 100, horizon: int = 64, steps: int = 100, repeats: int = 5) -> dict:
    """Sampler time per step with a free denoiser (constant ε): ours vs a loop over diffusers' DDPMScheduler.step."""
    from diffusers import DDPMScheduler

    schedule = Schedule()

    class Free:
        def __init__(self):
            self.schedule, self.clip_range, self.event_shape = schedule, 1.0, (horizon, 7)
            self.out = torch.full((n, horizon, 7), 0.1)

        def eps(self, x, t, obs):
            return self.out

    d = Free()
    ours = median_time(lambda: sample(d, n, obs=None, generator=torch.Generator().manual_seed(0)),
                       repeats=repeats, warmup=1)["median_s"]
    sched = schedule.diffusers_scheduler(DDPMScheduler, clip_sample=True, clip_sample_range=1.0)
    sched.set_timesteps(steps)

    def diffusers_loop():
        g = torch.Generator().manual_seed(0)
        x = torch.randn(n, horizon, 7, generator=g)
        for ts in sched.timesteps:
            x = sched.step(d.eps(x, ts, None), ts, x, generator=g).prev_sample

    ref = median_time(diffusers_loop, repeats=repeats, warmup=1)["median_s"]
    return {"ours_us_per_step": 1e6 * ours / steps, "diffusers_us_per_step": 1e6 * ref / steps}


def bench_sampling(n: int = 100, preset: str = "cpu", horizon: int = 64, device: str = "cpu", repeats: int = 3,
                   ula_repeats: int = 1, experts: tuple[int, ...] = (1, 2, 3), kind: str = DEFAULT_KIND) -> dict:
    """Trajectories/s for 1, 2, 3 composed policies with ddpm-100, ddim-10 and ula (defaults), the composed/single
    cost ratio per network evaluation, the sampler's step overhead, and a naive reference (one model call per expert
    per step through diffusers' DDPMScheduler.step) measured in the same run.

    Heavy: about 11 minutes with the defaults on 2 shared CPU cores at one thread (ula N=3 alone is
    600 ε-evaluations of 3 experts); pass a smaller ``n`` or ``experts`` for a quick look.
    """
    from diffusers import DDPMScheduler

    policies = random_policies(max(experts), preset, horizon, device, kind=kind)
    rows = policies[0].event_shape[0]
    q0 = torch.zeros(n, 7, device=device)
    runs = {"ddpm": ("ddpm", None, repeats), "ddim10": ("ddim", 10, repeats), "ula": ("ula", None, ula_repeats)}
    result: dict = {"machine": machine_info(), "n": n, "preset": preset, "horizon": horizon, "representation": kind,
                    "rows": rows, "device": str(device),
                    "note": "2 shared CPU cores: timings are noisy", "trajectories_per_s": {}}
    for k in experts:
        comp = Composition(policies[:k], [1.0 / k] * k, "blend")
        for name, (sampler, steps, reps) in runs.items():
            def go(sampler=sampler, steps=steps, comp=comp):
                sample(comp, n, obs=q0, sampler=sampler, steps=steps, generator=torch.Generator().manual_seed(0))

            warm = lambda comp=comp: sample(comp, n, obs=q0, sampler="ddim", steps=2,  # noqa: E731
                                            generator=torch.Generator().manual_seed(0))
            result["trajectories_per_s"][f"{name}_N{k}"] = n / _timed(go, reps, warm)
    sched = Schedule().diffusers_scheduler(DDPMScheduler, clip_sample=True,
                                           clip_sample_range=policies[0].clip_range)
    sched.set_timesteps(Schedule().T)

    def naive(k: int):
        g = torch.Generator().manual_seed(0)
        x = torch.randn(n, rows, 7, generator=g).to(device)
        with torch.inference_mode():
            for ts in sched.timesteps:
                tb = torch.full((n,), int(ts), dtype=torch.long, device=device)
                eps = sum(p.eps(x, tb, q0) for p in policies[:k]) / k
                x = sched.step(eps, ts, x, generator=g).prev_sample

    for k in experts:
        if k > 1:
            result["trajectories_per_s"][f"naive_ddpm_N{k}"] = n / _timed(lambda k=k: naive(k), repeats)
    result["eval_cost"] = bench_eval_cost(n, preset, horizon, device, kind=kind)
    result["step_overhead"] = bench_step_overhead(n, rows)
    return result
