"""The constraint flags that ``sample`` and ``compose`` share: --scene, --obstacle, --table, --goal, --end, ...

One frozen dataclass, mounted in each command without a prefix (``tyro.conf.arg(name="")``), so the flags,
their help and their defaults are written once; :meth:`ConstraintFlags.request` turns them into the
library's :class:`~motioncomp.commands.scenes.ConstraintRequest`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal, Optional

import tyro


@dataclass(frozen=True)
class ConstraintFlags:
    """Constraints composed with the policies (docs/constraints.md): a scene's obstacles and table, a goal."""

    scene: Optional[Path] = None
    """Scene file (docs/scenes.md): sample with its obstacles and table as constraints (docs/constraints.md)."""
    obstacle: Annotated[tuple[str, ...], tyro.conf.UseAppendAction] = ()
    """An obstacle sphere:X,Y,Z,R or box:X,Y,Z,HX,HY,HZ (m, FR3 base frame; repeatable; adds to --scene)."""
    table: Optional[float] = None
    """Height (m) of a table plane the arm must stay above (replaces the scene's)."""
    goal: Optional[str] = None
    """End-effector goal of the last state, x,y,z (m), x,y,z,roll,pitch,yaw (rad) or x,y,z,qw,qx,qy,qz (base frame).
    Solved by IK near where the skill would end, then pinned (see --end)."""
    end: Literal["auto", "keep", "free"] = "auto"
    """Where samples end. keep: at the skill's own end from each start (moved clear where it touches an obstacle), or
    at the --goal; free: nothing pinned, a --goal only guides; auto (default): keep when a scene or goal is given."""
    select: int = 1
    """Draw this many candidates per start and keep the best: collision-free first, then the lowest clearance cost."""
    constraint_weight: float = 1.0
    """Weight (>= 0) of every constraint in the composition (1: the guided x0 estimate itself)."""
    self_collision: bool = False
    """Also keep non-adjacent links apart (a constraint on the arm's spheres, docs/constraints.md)."""

    def request(self):
        """The :class:`~motioncomp.commands.scenes.ConstraintRequest` of these flags (None when none is set)."""
        from motioncomp.commands.scenes import constraint_request

        return constraint_request(self.scene, self.obstacle, self.table, self.goal, self.constraint_weight,
                                  self.self_collision, self.end, self.select)
