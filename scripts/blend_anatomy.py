"""Why Table II's blends are not the scaled superposition: what a product of two policies does at one q0.

For a few held-out initial states of a finished ``motioncomp reproduce`` run, draw many samples per
state from the reach+x policy, the circle-yz policy and their 0.5/0.5 blend (ddpm and ula, the
reproduce preset's settings), and compare, in joint space and in task space, the blend's mean and
spread at each state with

- the plain average of the two policies' means, (mu_r + mu_c) / 2: what ``interpolate-config``
  samples on average and, by FK, about where the scaled superposition lies;
- the product of the two policies' per-coordinate Gaussians, p_r^0.5 p_c^0.5: the precision-
  weighted mean (mu_r / var_r + mu_c / var_c) / (1 / var_r + 1 / var_c), with the harmonic variance.

    python scripts/blend_anatomy.py --run runs/paper [--states 8] [--per-state 64]

Prints a markdown table; about 2 minutes on 2 CPU cores.

MEASUREMENT (the quick preset's run of 2026-12-12, 8 states x 64 samples, 50-level grid):

    blend  joint: to average / to product [mrad]  task: to average / to product [mm]  spread blend/product/reach/circle
    ddpm                89.9 / 44.6                          49.4 / 41.2                    14.5 / 12.1 / 42.7 / 13.7
    ula                103.6 / 42.1                          57.8 / 39.2                    11.9 / 12.1 / 42.7 / 13.7
    (the two policies' means are 240 mrad, 152 mm apart)

At a fixed q0 the reach policy is three times wider than the circle policy (its reach length is a
random parameter), so the product p_r^0.5 p_c^0.5 is pulled toward the sharper circle: the blend's
mean sits twice as near the precision-weighted mean as the plain average, and its spread matches
the product's harmonic variance. That is why Table II's blends lie nearer the circle than the
scaled superposition w*reach & (1-w)*circle: a product of densities is not a superposition of
motions unless the two policies are equally sharp.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from motioncomp.diffusion.checkpoint import load_policy
from motioncomp.robot.kinematics import default_fk
from motioncomp.sampling.composition import Composition
from motioncomp.sampling.samplers import sample


def draw(denoiser, q0: np.ndarray, per_state: int, sampler: str, seed: int, **options) -> np.ndarray:
    """Joint displacements q_t - q0 (states, per_state, L, dof) of ``per_state`` samples at each q0."""
    obs = torch.as_tensor(np.repeat(q0, per_state, 0), dtype=torch.float32)
    x = sample(denoiser, len(obs), obs=obs, sampler=sampler, generator=torch.Generator().manual_seed(seed),
               **options)
    rep = getattr(denoiser, "representation", None) or denoiser.leaves[0].representation
    q = rep.decode(x.double().numpy(), np.repeat(q0, per_state, 0))
    return (q[:, 1:] - q[:, :1]).reshape(len(q0), per_state, *x.shape[1:])


def ee_path(q0: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Start-relative end-effector path (states, L, 3) of joint displacements dq (states, L, dof) from q0."""
    q = q0[:, None] + dq
    ee = default_fk().ee(np.concatenate([q0[:, None], q], 1))
    return ee[:, 1:] - ee[:, :1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, default=Path("runs/paper"))
    ap.add_argument("--states", type=int, default=8)
    ap.add_argument("--per-state", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    reach, circle = (load_policy(args.run / "policies" / p, "cpu") for p in ("reach+x", "circle-yz"))
    q0 = np.load(args.run / "eval/q0/q0.npy")[: args.states]
    n = args.per_state
    grid = {"steps": 50}
    d_r = draw(reach, q0, n, "ddpm", args.seed, **grid)
    d_c = draw(circle, q0, n, "ddpm", args.seed + 1, **grid)
    blend = Composition([reach, circle], [0.5, 0.5], "blend")
    blends = {"ddpm": draw(blend, q0, n, "ddpm", args.seed + 2, **grid),
              "ula": draw(blend, q0, n, "ula", args.seed + 3, mcmc_steps=4, **grid)}
    mu_r, mu_c, var_r, var_c = d_r.mean(1), d_c.mean(1), d_r.var(1) + 1e-10, d_c.var(1) + 1e-10
    average = 0.5 * (mu_r + mu_c)
    product = (mu_r / var_r + mu_c / var_c) / (1 / var_r + 1 / var_c)
    harmonic = 1 / (0.5 / var_r + 0.5 / var_c)
    ee = lambda dq: ee_path(q0, dq)  # noqa: E731
    print(f"{args.states} held-out states x {n} samples each; distances are RMS over states and time steps\n")
    print("| blend sampler | joint: blend mean to average [mrad] | joint: blend mean to product [mrad] "
          "| task: to average [mm] | task: to product [mm] | joint spread: blend / product / reach / circle [mrad] |")
    print("|---|---|---|---|---|---|")
    for name, d_b in blends.items():
        mu_b = d_b.mean(1)
        rms = lambda a, b: float(np.sqrt(((a - b) ** 2).mean()))  # noqa: E731
        task_rms = lambda a, b: float(np.sqrt(((ee(a) - ee(b)) ** 2).sum(-1).mean()))  # noqa: E731
        spread = [float(np.sqrt(v.mean())) * 1e3 for v in (d_b.var(1), harmonic, var_r, var_c)]
        print(f"| {name} | {1e3 * rms(mu_b, average):.1f} | {1e3 * rms(mu_b, product):.1f} | "
              f"{1e3 * task_rms(mu_b, average):.1f} | {1e3 * task_rms(mu_b, product):.1f} | "
              + " / ".join(f"{s:.1f}" for s in spread) + " |")
    gap = float(np.sqrt(((mu_r - mu_c) ** 2).mean()))
    print(f"\nreference: RMS gap between the two policies' means {1e3 * gap:.1f} mrad, "
          f"{1e3 * float(np.sqrt(((ee(mu_r) - ee(mu_c)) ** 2).sum(-1).mean())):.1f} mm in task space")


if __name__ == "__main__":
    main()
