"""Joint goals for end pinning: an end-effector goal solved by IK near where the skill would end, or each
sample's own unconstrained end kept (and moved off an obstacle only where it collides).

EDMP's rule picks the goal configuration: among several IK solutions (here seeded from the raw draws' end
states), the one with the lowest clearance cost, then the one nearest the skill's own end. A goal below the
table or the floor, inside an obstacle, out of reach, or whose every IK solution touches an obstacle is a
one-line error that names the distance or the obstacle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene.arm import min_clearance, obstacle_distance
from motioncomp.scene.collide import SceneChecker
from motioncomp.scene.shapes import Scene

REACHED_M = 2e-3  # an IK solution counts when its hand is this close to the goal
MAX_SEEDS = 8  # IK solves per goal
MARGIN_M = 0.02  # the clearance the cost asks of a goal configuration
HOLD = 0.1  # weight of the hand's displacement (cm²) against the clearance cost when an end is cleared
MAX_HAND_MOVE_M = 0.10  # a cleared end whose hand moved farther than this no longer keeps the skill's end


@dataclass(frozen=True)
class GoalPose:
    """An end-effector goal: a position (3,) in metres and, optionally, a rotation matrix (3, 3)."""

    position: np.ndarray
    rotation: np.ndarray | None = None


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def goal_pose(values) -> GoalPose:
    """``x,y,z`` (3 numbers), ``x,y,z,roll,pitch,yaw`` (6; rad, Z-Y-X) or ``x,y,z,qw,qx,qy,qz`` (7) as a goal pose."""
    from motioncomp.scene import parse_goal

    v = np.asarray([float(x) for x in values], dtype=np.float64)
    if len(v) not in (3, 6, 7):
        raise MotioncompError(f"--goal takes x,y,z, x,y,z,roll,pitch,yaw or x,y,z,qw,qx,qy,qz; got {len(v)} numbers")
    if not np.all(np.isfinite(v)):
        raise MotioncompError(f"--goal must be finite numbers, got {', '.join(f'{x:g}' for x in v)}")
    position = parse_goal(v[:3])
    if len(v) == 3:
        return GoalPose(position)
    if len(v) == 6:
        return GoalPose(position, _rpy_matrix(*v[3:]))
    q = v[3:]
    if not 0.5 < np.linalg.norm(q) < 2.0:
        raise MotioncompError(f"--goal's quaternion qw,qx,qy,qz must be (close to) unit length, got norm {np.linalg.norm(q):.3g}")
    w, x, y, z = q / np.linalg.norm(q)
    return GoalPose(position, np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                                        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                                        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]))


def check_goal_point(scene: Scene, position: np.ndarray) -> None:
    """One-line error for a goal point below the floor or the scene's table, or inside one of its obstacles."""
    z = float(position[2])
    floor = 0.0 if scene.table is None else max(0.0, float(scene.table))
    if z <= floor:
        where = "the floor" if scene.table is None or scene.table <= 0 else f"the table (z = {scene.table:.3f} m)"
        raise MotioncompError(f"goal z = {z:.3f} m is not above {where}")
    p = torch.as_tensor(np.asarray(position, dtype=np.float64))
    for name, o in zip(scene.names(), scene.obstacles):
        d = float(obstacle_distance(o, p, 0.0))
        if d < 0:
            raise MotioncompError(f"goal ({', '.join(f'{c:.3f}' for c in position)}) lies inside obstacle '{name}' "
                                  f"({100 * -d:.1f} cm deep)")


def _clearance_cost(scene: Scene, q: np.ndarray) -> np.ndarray:
    """hinge²(margin − clearance) in cm² of each configuration q (K, 7), arm spheres to the scene (0 when empty)."""
    if scene.empty:
        return np.zeros(len(q))
    c = min_clearance(scene, torch.as_tensor(q, dtype=torch.float64)).numpy()
    return np.square(np.clip(100.0 * (MARGIN_M - c), 0.0, None))


def ik_candidates(pose: GoalPose, seeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """IK solutions (K, 7) for ``pose`` from up to :data:`MAX_SEEDS` seed configurations (K, 7) and their position
    errors (K,) in metres (inf outside the joint limits). Without a rotation each solve first keeps its seed's hand
    orientation and, where that cannot reach the point, lets the orientation go (position only)."""
    from motioncomp.robot.ik import DiffIK, IKConfig

    ik, loose = DiffIK(), None
    seeds = np.asarray(seeds, dtype=np.float64)[:MAX_SEEDS]
    out, err = [], []
    for s in seeds:
        rot = ik.pose(s)[1] if pose.rotation is None else pose.rotation
        q, e = ik.solve(pose.position, rot, q_init=s, posture=s)
        if pose.rotation is None and not (e < REACHED_M and ik.within_limits(q)):
            loose = DiffIK(IKConfig(orientation_cost=0.0)) if loose is None else loose
            q, e = loose.solve(pose.position, rot, q_init=s, posture=s)
        out.append(q)
        err.append(e if ik.within_limits(q) else np.inf)
    return np.array(out), np.array(err)


def _free(scene: Scene, q: np.ndarray) -> tuple[np.ndarray, list[list[str]]]:
    """Whether each configuration of q (K, 7) is clear of the scene's obstacles and of itself (MuJoCo meshes), and
    what each touches (``"itself"`` for the arm's own links)."""
    checker = SceneChecker(scene)
    touched = [checker.touching(s) + (["itself"] if checker.self_touching(s) else []) for s in q]
    return np.array([not t for t in touched], dtype=bool), touched


def _pick(candidates: np.ndarray, cost: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Per row of ``ends`` (N, 7): the candidate of lowest cost, then the nearest to that row's end."""
    best = cost <= cost.min() + 1e-9
    pool = candidates[best]
    near = np.linalg.norm(ends[:, None] - pool[None], axis=-1).argmin(1)
    return pool[near]


def solve_goal(pose: GoalPose, scene: Scene, ends: np.ndarray) -> np.ndarray:
    """Joint goals (N, 7) reaching ``pose`` for samples whose unconstrained ends are ``ends`` (N, 7): IK seeded from
    the ends (:func:`ik_candidates`), the solutions clear of the scene kept, then per row the lowest clearance cost
    and the nearest to its end (one-line errors for a goal out of reach or inside an obstacle)."""
    check_goal_point(scene, pose.position)
    ends = np.asarray(ends, dtype=np.float64)
    order = np.argsort(np.linalg.norm(ends - np.median(ends, 0), axis=1))
    seeds = ends[order[np.unique(np.linspace(0, len(ends) - 1, min(MAX_SEEDS, len(ends))).round().astype(int))]]
    q, err = ik_candidates(pose, seeds)
    reached = err < REACHED_M
    if not reached.any():
        raise MotioncompError(f"goal ({', '.join(f'{c:.3f}' for c in pose.position)}) is out of the FR3's reach "
                              f"here: the closest IK solution inside the joint limits ends {100 * np.min(err):.1f} cm from it")
    q = q[reached]
    free, touched = _free(scene, q)
    if not free.any():
        what = "itself" if touched[0][0] == "itself" else f"obstacle '{touched[0][0]}'"
        raise MotioncompError(f"every IK solution for goal ({', '.join(f'{c:.3f}' for c in pose.position)}) puts the "
                              f"arm into {what}")
    q = q[free]
    return _pick(q, _clearance_cost(scene, q), ends)


def clear_configurations(scene: Scene, q: np.ndarray, iterations: int = 150, lr: float = 0.01) -> np.ndarray:
    """Configurations near q (K, 7) whose arm keeps :data:`MARGIN_M` from the scene: Adam on the clearance cost of
    the arm's spheres plus the squared hand displacement (cm², weight ``HOLD``), inside the joint limits."""
    from motioncomp.constraints.costs import ClearanceCost, ee_positions
    from motioncomp.robot.fr3 import joint_limits

    lo, hi = (torch.as_tensor(v, dtype=torch.float64) for v in joint_limits())
    start = torch.as_tensor(np.asarray(q, dtype=np.float64))
    cost = ClearanceCost(scene, MARGIN_M)
    with torch.inference_mode(False), torch.enable_grad():
        hand = ee_positions(start).detach()
        z = start.clone().requires_grad_(True)
        opt = torch.optim.Adam([z], lr=lr)
        for _ in range(iterations):
            opt.zero_grad()
            loss = cost(z[:, None]) + HOLD * (100.0 * (ee_positions(z) - hand)).square().sum(-1)
            loss.sum().backward()
            opt.step()
            with torch.no_grad():
                z.copy_(torch.minimum(torch.maximum(z, lo), hi))
    return z.detach().numpy()


def keep_ends(scene: Scene, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each sample keeps its unconstrained end ``ends`` (N, 7) as its joint goal; where that end touches an obstacle
    (the arm's MuJoCo meshes, or the spheres the guidance's cost uses) the nearest configuration with clearance
    (:func:`clear_configurations`) replaces it. Returns the goals (N, 7) and which rows have one (N,) bool: an end
    that cannot be cleared, meshes and spheres, with its hand within :data:`MAX_HAND_MOVE_M` of where it was is
    left free."""
    from motioncomp.robot.kinematics import default_fk

    ends = np.asarray(ends, dtype=np.float64)
    goals, active = ends.copy(), np.ones(len(ends), dtype=bool)
    hit = np.flatnonzero(~_clear(scene, ends))
    if len(hit):
        moved = clear_configurations(scene, ends[hit])
        fk = default_fk()
        ok = _clear(scene, moved) & (np.linalg.norm(fk.ee(moved) - fk.ee(ends[hit]), axis=1) <= MAX_HAND_MOVE_M)
        goals[hit[ok]] = moved[ok]
        active[hit[~ok]] = False
    return goals, active


def _clear(scene: Scene, q: np.ndarray) -> np.ndarray:
    """Whether each configuration of q (K, 7) touches no obstacle, by the meshes and by the arm's spheres."""
    spheres = min_clearance(scene, torch.as_tensor(q, dtype=torch.float64)).numpy() >= 0.0
    return spheres & _free(scene, q)[0]
