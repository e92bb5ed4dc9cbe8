"""Cost of constraints in sampling, and the equality of the differentiable geometry with MuJoCo.

1. Time per sample of a policy alone and of the policy times a 4-obstacle scene (plus the table), for ddpm and
   ddim, with the network of a preset (random weights: the cost depends on the architecture only), B-spline
   x with 12 control points, 64-step trajectories, at the constraint defaults and at other (steps, levels), and
   at the defaults with the self-collision cost added.
   Times interleave the variants and take the median of ``--repeats`` runs.
2. Torch kinematics vs ``mj_kinematics`` (body positions, rotations), the analytic sphere Jacobian vs autograd,
   and each signed distance vs MuJoCo's ``mj_geomDistance`` between a sphere geom and the obstacle geom.

    python -m motioncomp.bench.constraints [--preset cpu] [--n 16] [--repeats 5]

Prints markdown; the numbers are in docs/constraints.md.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
import torch

from motioncomp.bench.common import machine_info
from motioncomp.bench.sampling import random_policies
from motioncomp.constraints import constrain, scene_constraints
from motioncomp.robot.fr3 import home_qpos, load_fr3
from motioncomp.sampling.samplers import sample
from motioncomp.scene import Box, Capsule, Scene, Sphere, scene_model
from motioncomp.scene.arm import default_arm
from motioncomp.scene.distance import sphere_box, sphere_capsule, sphere_plane, sphere_sphere
from motioncomp.scene.torch_fk import TorchKinematics

SCENE = Scene((Sphere((0.45, 0.25, 0.45), 0.05), Box((0.35, -0.3, 0.35), (0.05, 0.08, 0.05)),
               Sphere((0.6, 0.0, 0.3), 0.04), Capsule((0.2, 0.45, 0.1), (0.2, 0.45, 0.6), 0.03)), table=0.0)


def _time(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def timing(preset: str, n: int, repeats: int) -> list[str]:
    """Markdown rows: sampler, variant, seconds per sample (median), ratio to the policy alone."""
    (policy,) = random_policies(1, preset, horizon=64, kind="bspline")
    obs = torch.tensor(np.tile(home_qpos(), (n, 1)), dtype=torch.float32)
    variants = {"policy alone": policy}
    for steps, levels in ((4, 0.3), (2, 0.3), (1, 0.3), (4, 0.15)):
        cons = scene_constraints(policy, SCENE, steps=steps, levels=levels)
        variants[f"+ scene, K={steps}, last {levels:.0%}"] = constrain(policy, cons, [1.0])
    both = scene_constraints(policy, SCENE, self_collision=True)
    variants["+ scene + self-collision, K=4, last 30%"] = constrain(policy, both, [1.0])
    rows = []
    for sampler in ("ddpm", "ddim"):
        times = {k: [] for k in variants}
        for _ in range(repeats):  # interleaved, so a load change hits every variant alike
            for k, den in variants.items():
                times[k] += _time(lambda: sample(den, n, obs=obs, sampler=sampler,
                                                 generator=torch.Generator().manual_seed(0)), 1)
        base = np.median(times["policy alone"])
        for k in variants:
            med = np.median(times[k])
            rows.append(f"| {sampler} | {k} | {1e3 * med / n:.1f} | {med / base:.2f}x |")
    return rows


def equality(n: int = 200) -> list[str]:
    """Markdown rows: the largest differences of the differentiable geometry against MuJoCo."""
    m = load_fr3()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    q = rng.uniform(m.jnt_range[:, 0], m.jnt_range[:, 1], (n, 7))
    x, R = TorchKinematics(m).frames(torch.tensor(q))
    ex = er = 0.0
    for i in range(n):
        d.qpos[:] = q[i]
        mujoco.mj_kinematics(m, d)
        ex = max(ex, float(np.abs(x[i].numpy() - d.xpos).max()))
        er = max(er, float(np.abs(R[i].numpy() - d.xmat.reshape(-1, 3, 3)).max()))
    arm = default_arm()
    z = torch.tensor(q[:, None]).requires_grad_(True)
    ga = torch.autograd.grad(arm.centres(z).sum(), z)[0]
    z2 = torch.tensor(q[:, None]).requires_grad_(True)
    gb = torch.autograd.grad(arm.centres(z2, autograd=True).sum(), z2)[0]
    return [f"| torch FK body positions vs mj_kinematics ({n} random q) | {ex:.1e} m |",
            f"| torch FK rotations vs mj_kinematics | {er:.1e} |",
            f"| analytic sphere Jacobian vs autograd | {float((ga - gb).abs().max()):.1e} |",
            *distances()]


def distances(n: int = 300) -> list[str]:
    """Each analytic sphere-obstacle distance against mj_geomDistance for random sphere centres near it."""
    rng = np.random.default_rng(1)
    t = lambda v: torch.tensor(v, dtype=torch.float64)  # noqa: E731
    box = Box((0.3, 0.1, 0.4), (0.05, 0.1, 0.03), (0.9, 0.1, -0.3, 0.2))
    cap = Capsule((0.1, -0.2, 0.3), (0.3, 0.1, 0.5), 0.04)
    ball = Sphere((0.2, 0.3, 0.5), 0.06)
    rows = []
    for shape, centre, fn in (
            (ball, ball.center, lambda p: sphere_sphere(p, 0.03, t(ball.center), ball.radius)),
            (box, box.center, lambda p: sphere_box(p, 0.03, t(box.center), t(box.rotation()), t(box.half_extents))),
            (cap, cap.start, lambda p: sphere_capsule(p, 0.03, t(cap.start), t(cap.end), cap.radius))):
        m = scene_model(Scene((shape, Sphere((0.0, 0.0, 2.0), 0.03, "probe"))), "fr3")
        d = mujoco.MjData(m)
        g_shape, g_probe = m.geom(f"scene:{shape.kind}_0").id, m.geom("scene:probe").id
        pts = np.array(centre) + rng.uniform(-0.25, 0.25, (n, 3))
        ours = fn(t(pts)).numpy()
        errs = []
        for p, o in zip(pts, ours):
            m.geom_pos[g_probe] = p  # the probe sphere is a geom of the fixed obstacle body: move it in the model
            mujoco.mj_kinematics(m, d)
            errs.append(abs(o - mujoco.mj_geomDistance(m, d, g_shape, g_probe, 1.0, None)))
        inside = int((ours < 0).sum())
        rows.append(f"| sphere-{shape.kind} vs mj_geomDistance ({n} points, {inside} penetrating) | "
                    f"{max(errs):.1e} m |")
    p = t(rng.uniform(-1, 1, (n, 3)))
    rows.append(f"| sphere-plane vs z - h - r | {float((sphere_plane(p, 0.03, 0.1) - (p[:, 2] - 0.13)).abs().max()):.1e} m |")
    return rows


def main() -> None:
    """Print both tables."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="cpu")
    ap.add_argument("--n", type=int, default=16)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    torch.set_num_threads(1)
    print(machine_info())
    print("| sampler | variant | ms per sample | vs policy alone |\n|---|---|---|---|")
    print("\n".join(timing(a.preset, a.n, a.repeats)))
    print("\n| check | largest difference |\n|---|---|")
    print("\n".join(equality()))


if __name__ == "__main__":
    main()
