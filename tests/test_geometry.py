"""Differentiable geometry: torch kinematics equal to MuJoCo's, the arm's sphere cover, signed distances."""

import json

import mujoco
import numpy as np
import pytest
import torch

from motioncomp.robot.fr3 import load_fr3
from motioncomp.scene import distance
from motioncomp.scene.arm import ArmSpheres, clearances
from motioncomp.scene.fit_spheres import DATA, collision_meshes
from motioncomp.scene.shapes import Box, Capsule, Scene, Sphere
from motioncomp.scene.torch_fk import TorchKinematics

VOLUME_FACTOR = 3.0  # the spheres' summed volume over the meshes' (fitted: 2.92x; the union: 2.20x)


def _random_q(n, seed=0):
    m = load_fr3()
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    return np.random.default_rng(seed).uniform(lo, hi, (n, 7))


def test_torch_kinematics_equals_mujoco():
    m = load_fr3()
    d = mujoco.MjData(m)
    q = _random_q(64)
    x, R = TorchKinematics(m).frames(torch.tensor(q))
    for i in range(len(q)):
        d.qpos[:] = q[i]
        mujoco.mj_kinematics(m, d)
        assert np.abs(x[i].numpy() - d.xpos).max() < 1e-9
        assert np.abs(R[i].numpy() - d.xmat.reshape(-1, 3, 3)).max() < 1e-9


def test_sphere_centres_follow_the_bodies_and_have_gradients():
    arm = ArmSpheres()
    q = torch.tensor(_random_q(3, seed=1), requires_grad=True)
    c = arm.centres(q)
    assert c.shape == (3, len(arm), 3)
    c.sum().backward()
    assert torch.isfinite(q.grad).all() and q.grad.abs().sum() > 0


def test_analytic_jacobian_equals_autograd_through_the_torch_chain():
    arm = ArmSpheres()
    q = torch.tensor(_random_q(5, seed=3)).reshape(5, 1, 7).expand(5, 2, 7).contiguous()
    w = torch.randn(5, 2, len(arm), 3, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    grads = []
    for autograd in (False, True):
        z = q.clone().requires_grad_(True)
        c = arm.centres(z, autograd=autograd)
        grads.append((c, torch.autograd.grad((w * c).sum() + (c ** 3).sum(), z)[0]))
    assert (grads[0][0] - grads[1][0]).abs().max() < 1e-12
    assert (grads[0][1] - grads[1][1]).abs().max() < 1e-10


def test_every_collision_mesh_vertex_is_inside_the_spheres():
    m = load_fr3()
    data = json.loads(DATA.read_text())
    spheres = data["spheres"]
    total = 0.0
    for body, (verts, _) in collision_meshes(m).items():
        mine = [s for s in spheres if s["body"] == body]
        c = np.array([s["center"] for s in mine])
        r = np.array([s["radius"] for s in mine])
        outside = (np.linalg.norm(verts[:, None] - c[None], axis=-1) - r[None]).min(1)
        assert outside.max() <= 0.01, body  # within 1 cm (the fit contains them: max <= 0)
        total += float((4 / 3 * np.pi * r ** 3).sum())
    from motioncomp.scene.fit_spheres import mesh_volume
    mesh = sum(mesh_volume(v, f) for v, f in collision_meshes(m).values())
    assert 1.0 < total / mesh <= VOLUME_FACTOR


def _brute_box(p, center, R, half, n=61):
    u = np.linspace(-1, 1, n)
    g = np.stack(np.meshgrid(u, u, u, indexing="ij"), -1).reshape(-1, 3) * half
    surface = g[np.isclose(np.abs(g / half), 1).any(1)] @ R.T + center
    return np.linalg.norm(surface - p, axis=1).min()


def test_signed_distances_against_known_values_and_brute_force():
    p = torch.tensor([[0.0, 0.0, 1.0], [0.0, 0.0, 0.05]], dtype=torch.float64)
    np.testing.assert_allclose(distance.sphere_sphere(p, 0.1, torch.zeros(3, dtype=torch.float64), 0.2),
                               [0.7, -0.25])
    np.testing.assert_allclose(distance.sphere_plane(p, 0.1, 0.0), [0.9, -0.05])
    a, b = torch.tensor([0.0, -1, 0.5], dtype=torch.float64), torch.tensor([0.0, 1, 0.5], dtype=torch.float64)
    np.testing.assert_allclose(distance.sphere_capsule(p, 0.1, a, b, 0.05), [0.35, 0.3])
    box = Box((0.1, 0.2, 0.3), (0.1, 0.2, 0.05), (0.8, 0.2, -0.3, 0.4))
    R, c, h = box.rotation(), np.array(box.center), np.array(box.half_extents)
    rng = np.random.default_rng(0)
    pts = c + rng.uniform(-0.4, 0.4, (40, 3))
    d = distance.sphere_box(torch.tensor(pts), 0.0, torch.tensor(c), torch.tensor(R), torch.tensor(h)).numpy()
    inside = (np.abs((pts - c) @ R) <= h).all(1)
    for i, q in enumerate(pts):
        ref = _brute_box(q, c, R, h)
        tol = 2 / 60 * h.max() * np.sqrt(3) / 2  # the farthest a point of the 61^3 grid's faces is from a surface point
        assert abs(abs(d[i]) - ref) <= tol
        assert (d[i] < 0) == inside[i]


def test_clearances_shape_and_table_mask():
    scene = Scene((Sphere((0.5, 0, 0.5), 0.05), Capsule((0, 0.5, 0), (0, 0.5, 1), 0.02)), table=0.0)
    q = torch.tensor(_random_q(4, seed=2))
    c = clearances(scene, q)
    arm = ArmSpheres()
    assert c.shape == (4, len(arm), 3)
    base = ~arm.table_mask
    assert torch.isinf(c[:, base, 2]).all() and torch.isfinite(c[:, ~base, :]).all()
