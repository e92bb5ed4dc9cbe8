"""Fixed-seed sampler runs whose outputs pin each sampler's arithmetic and noise order (tests/test_sampler_regression.py).

``python tests/sampler_cases.py OUT.npz [--policies]`` records every case's x0 (and the floats of its stats)
into OUT.npz; the test compares fresh runs against the stored analytic cases. ``--policies`` adds runs on tiny
random DiT policies (clip range, joint box), for a same-machine comparison only.
"""

from __future__ import annotations

import sys

import numpy as np
import torch

from motioncomp.sampling.composition import Composition
from motioncomp.sampling.samplers import sample
from motioncomp.toy.energy import GaussianMixtureEnergy

# name -> (sampler, steps, options). The product's weights sum to 1.5, so the final level's division shows.
ANALYTIC = {
    "ddpm": ("ddpm", None, {}),
    "ddpm-20": ("ddpm", 20, {}),
    "ddim": ("ddim", None, {}),
    "ddim-eta": ("ddim", 25, {"eta": 0.5}),
    "ula": ("ula", 20, {}),
    "ula-opts": ("ula", None, {"mcmc_steps": 2, "step_scale": 8.0, "levels": (3, 40), "max_step": 0.01,
                               "stable": False}),
    "uhmc": ("uhmc", 25, {}),
    "uhmc-opts": ("uhmc", None, {"mcmc_steps": 1, "leapfrog": 3, "damping": 0.5, "levels": (0, 60)}),
    "smc": ("smc", 25, {"particles": 3}),
    "smc-ula": ("smc", 25, {"particles": 2, "moves": "ula", "move_every": "resample", "ess_threshold": 0.9}),
    "mala": ("mala", 25, {}),
    "hmc": ("hmc", 25, {"mcmc_steps": 2, "cap_scale": 8.0, "step_scale": 64.0}),
}
POLICY = {f"policy-{s}": (s, 10, {"levels": (0, 30)} if s not in ("ddpm", "ddim") else {})
          for s in ("ddpm", "ddim", "ula", "uhmc", "smc")}
N = 12


def energy_product() -> Composition:
    """Two energy Gaussians in 2-D, weights (1, 0.5): an analytic product every sampler runs on."""
    experts = [GaussianMixtureEnergy.gaussian((1.0, 2.0), 1.0), GaussianMixtureEnergy.gaussian((-1.0, 0.5), 2.0)]
    return Composition(experts, (1.0, 0.5), "product")


def run_case(denoiser, sampler: str, steps, options: dict, obs=None, seed: int = 7) -> tuple[torch.Tensor, dict]:
    """(x0, stats) of one fixed-seed run."""
    stats: dict = {}
    x = sample(denoiser, N, obs=obs, sampler=sampler, steps=steps, generator=torch.Generator().manual_seed(seed),
               stats=stats, **options)
    return x, stats


def stat_floats(stats: dict) -> np.ndarray:
    """Every number in ``stats`` (sorted keys, nested dicts and lists flattened) as one float64 array."""
    out: list[float] = []

    def walk(v):
        if isinstance(v, dict):
            for k in sorted(v):
                walk(v[k])
        elif isinstance(v, (list, tuple)):
            for e in v:
                walk(e)
        elif isinstance(v, (int, float)) and v is not None:
            out.append(float(v))

    walk(stats)
    return np.asarray(out, dtype=np.float64)


def record(path: str, policies: bool) -> None:
    """Run every case and save x0 and stats floats per case into ``path``."""
    comp, arrays = energy_product(), {}
    for name, (sampler, steps, options) in ANALYTIC.items():
        x, stats = run_case(comp, sampler, steps, options)
        arrays[name], arrays[f"{name}/stats"] = x.numpy(), stat_floats(stats)
    if policies:
        from motioncomp.bench.sampling import random_policies

        torch.manual_seed(0)  # the DiT's initialisation draws from the global generator
        pol = Composition(random_policies(2, "tiny", horizon=16), (0.7, 0.6), "product")
        obs = torch.zeros(N, 7)
        obs[N // 2:] = 0.1
        for name, (sampler, steps, options) in POLICY.items():
            x, stats = run_case(pol, sampler, steps, options, obs=obs)
            arrays[name], arrays[f"{name}/stats"] = x.numpy(), stat_floats(stats)
    np.savez(path, **arrays)


if __name__ == "__main__":
    torch.set_num_threads(1)
    record(sys.argv[1], "--policies" in sys.argv)
