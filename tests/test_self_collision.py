"""The self-collision cost: zero at home, positive where the collision meshes of non-adjacent links touch, and its
gradient moves the arm apart."""

import mujoco
import numpy as np
import torch

from motioncomp.constraints import scene_constraints
from motioncomp.constraints.self_collision import EXCLUDED_PAIRS, SelfCollisionCost, checked_pairs, self_distances
from motioncomp.robot.fr3 import home_qpos, load_fr3
from motioncomp.scene.arm import default_arm

# A joint vector (within the limits) where MuJoCo's meshes of fr3_link0 touch those of fr3_link5 and fr3_link6.
FOLDED = [-1.862, 1.676, 0.093, -2.707, 0.693, 3.63, 0.682]


def _mesh_self_contacts(q) -> set:
    m = load_fr3()
    d = mujoco.MjData(m)
    d.qpos[:7] = q
    mujoco.mj_forward(m, d)
    names = {tuple(sorted((m.body(m.geom_bodyid[c.geom1]).name, m.body(m.geom_bodyid[c.geom2]).name)))
             for c in d.contact[: d.ncon]}
    return {n for n in names if "world" not in n}


def _trajectory(q) -> torch.Tensor:
    return torch.tensor(np.tile(q, (1, 5, 1)), dtype=torch.float64)


def test_no_pair_of_one_link_or_adjacent_links_or_excluded_links_is_checked():
    arm = default_arm()
    i, j = checked_pairs(arm)
    assert len(i) > 0
    for a, b in zip(i, j):
        x, y = sorted((arm.body_names[a], arm.body_names[b]))
        assert abs(int(x[-1]) - int(y[-1])) >= 2 and (x, y) not in EXCLUDED_PAIRS


def test_zero_at_home_and_positive_with_a_descending_gradient_where_links_touch():
    cost = SelfCollisionCost()
    assert cost(_trajectory(home_qpos())).item() == 0.0
    assert float(self_distances(torch.tensor(home_qpos())).min()) > 0.03  # every checked pair 3 cm apart at home
    assert ("fr3_link0", "fr3_link5") in _mesh_self_contacts(FOLDED)  # the meshes collide here
    q = _trajectory(FOLDED).requires_grad_(True)
    c = cost(q)
    (g,) = torch.autograd.grad(c.sum(), q)
    assert c.item() > 100.0  # more than (10 cm)² of overlap, in cm², summed over the states
    moved = (q - 1e-5 * g).detach()  # a small gradient step (the cost is in cm², its gradient large)
    assert cost(moved).item() < c.item()
    assert float(self_distances(moved[0, 0]).min()) > float(self_distances(q[0, 0].detach()).min())


def test_self_collision_is_off_unless_asked_for():
    from motioncomp.diffusion.representation import Representation
    from motioncomp.toy.trajectory_prior import GaussianTrajectories

    rep = Representation.for_robot(kind="bspline:4", horizon=8)
    prior = GaussianTrajectories(rep, np.zeros((4, 7)), 0.1)
    assert scene_constraints(prior) == []
    (expert,) = scene_constraints(prior, self_collision=True)
    assert expert.name == "self_collision"
