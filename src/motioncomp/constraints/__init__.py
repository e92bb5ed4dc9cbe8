"""Constraints as experts: trajectory costs (obstacle clearance, the table, an end-effector goal, via points,
joint-limit margins, self-collision) whose ε guides the prior's x0 estimate, composed with policies like any other expert."""

from motioncomp.constraints.build import constrain, scene_constraints
from motioncomp.constraints.costs import ClearanceCost, JointLimitCost, PointCost
from motioncomp.constraints.expert import ConstraintExpert
from motioncomp.constraints.self_collision import SelfCollisionCost

__all__ = ["ClearanceCost", "ConstraintExpert", "JointLimitCost", "PointCost", "SelfCollisionCost", "constrain", "scene_constraints"]
