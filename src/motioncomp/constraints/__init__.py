"""Constraints as experts: trajectory costs (obstacle clearance, the table, an end-effector goal, via points,
joint-limit margins) whose ε guides the prior's x0 estimate, composed with policies like any other expert."""

from motioncomp.constraints.build import constrain, scene_constraints
from motioncomp.constraints.costs import ClearanceCost, JointLimitCost, PointCost
from motioncomp.constraints.expert import ConstraintExpert

__all__ = ["ClearanceCost", "ConstraintExpert", "JointLimitCost", "PointCost", "constrain", "scene_constraints"]
