"""The explorer's goal: a marker under a transform gizmo whose release moves the end-effector goal and resamples.

The goal is kept as the numbers ``--goal`` takes (``x,y,z``, with roll-pitch-yaw or a quaternion after them), so
the printed ``motioncomp compose`` command (:func:`goal_arguments`) parses to the very goal the samples on screen
were pinned to. The gizmo only translates: its release replaces x,y,z and keeps the orientation numbers.
:func:`placed_goal` refuses a goal below the floor or the table, inside an obstacle or beyond the FR3's reach
in one line before anything is sampled; a goal the IK cannot reach is refused by the sampling itself (the app
then shows the error and puts the marker back).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import mujoco
import numpy as np

from motioncomp.commands.scenes import ConstraintRequest
from motioncomp.constraints.goals import check_goal_point, goal_pose
from motioncomp.scene.shapes import Scene

GOAL_COLOR = (20, 160, 60)
GOAL_RADIUS = 0.015  # m: the drawn ball


def goal_numbers_of(c: ConstraintRequest) -> tuple[float, ...] | None:
    """``--goal`` numbers for the constraints' goal: x,y,z, then its rotation as a quaternion qw,qx,qy,qz if it has
    one (None without a goal)."""
    if c.goal is None:
        return None
    numbers = tuple(float(v) for v in c.goal)
    if c.goal_rotation is None:
        return numbers
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(c.goal_rotation, dtype=np.float64))
    return numbers + tuple(float(v) for v in quat)


def placed_goal(c: ConstraintRequest, numbers: Sequence[float], scene: Scene | None = None) -> ConstraintRequest:
    """``c`` with its goal parsed from ``--goal`` ``numbers`` (3, 6 or 7); one-line errors for a goal below the floor
    or the table, inside an obstacle of ``scene`` (default: ``c``'s) or beyond the FR3's reach."""
    pose = goal_pose(numbers)
    check_goal_point(c.scene if scene is None else scene, pose.position)
    return replace(c, goal=tuple(float(v) for v in pose.position),
                   goal_rotation=None if pose.rotation is None else tuple(pose.rotation.ravel().tolist()))


def with_goal_numbers(c: ConstraintRequest | None) -> tuple[ConstraintRequest | None, tuple[float, ...] | None]:
    """``c`` with its goal as the ``--goal`` numbers of :func:`goal_numbers_of` parse (a rotation through its
    quaternion, so the printed command reproduces it bit for bit), and those numbers (None without a goal)."""
    numbers = None if c is None else goal_numbers_of(c)
    return (c, None) if numbers is None else (placed_goal(c, numbers), numbers)


def goal_arguments(c: ConstraintRequest, numbers: Sequence[float] | None = None) -> list[str]:
    """The ``--goal`` (from ``numbers``, default :func:`goal_numbers_of`), ``--end`` and ``--self-collision``
    arguments of ``c`` that ``compose`` needs (``--goal=...``: a value starting with a minus is not a flag)."""
    args = []
    if c.goal is not None:
        values = goal_numbers_of(c) if numbers is None else numbers
        args.append("--goal=" + ",".join(repr(float(v)) for v in values))
    if c.end != "auto":
        args += ["--end", c.end]
    return args + (["--self-collision"] if c.self_collision else [])


def median_end(ee: np.ndarray) -> np.ndarray:
    """The median (per coordinate) of where the end-effector paths ``ee`` (N, T, 3) end: where "add goal" puts it."""
    return np.median(np.asarray(ee, dtype=np.float64)[:, -1], axis=0)


class GoalView:
    """The goal marker (a ball under a translate-only gizmo) and, while there is no goal, an "add goal" button.

    ``on_release(position)`` is called when the gizmo is let go (viser's ``on_update`` of phase ``"end"``),
    ``on_add()`` when the button is clicked; :meth:`place` moves the marker from code.
    """

    def __init__(self, server, numbers: Sequence[float] | None, on_release: Callable[[np.ndarray], None],
                 on_add: Callable[[], None], root: str = "/goal"):
        self.server, self.root, self.on_release = server, root, on_release
        self.numbers = None if numbers is None else tuple(float(v) for v in numbers)
        self.control = None
        with server.gui.add_folder("Goal"):
            self.label = server.gui.add_markdown("no goal")
            self.add_button = server.gui.add_button("add goal")
            self.add_button.on_click(lambda _: on_add())
        self.add_button.visible = self.numbers is None
        if self.numbers is not None:
            self.place(self.numbers)

    def place(self, numbers: Sequence[float]) -> None:
        """Make ``numbers`` (``--goal``'s) the goal and put the marker at its x,y,z (creating it the first time)."""
        self.numbers = tuple(float(v) for v in numbers)
        position = self.numbers[:3]
        if self.control is None:
            self.control = self.server.scene.add_transform_controls(
                f"{self.root}/marker", scale=0.1, position=position, disable_rotations=True, depth_test=False)
            self.control.on_update(self.on_gizmo)
            self.server.scene.add_icosphere(f"{self.root}/marker/ball", radius=GOAL_RADIUS, color=GOAL_COLOR)
        else:
            self.control.position = position
        self.label.content = f"goal ({', '.join(f'{v:.3f}' for v in position)}) m: drag the green ball's gizmo"
        self.add_button.visible = False

    def clear(self) -> None:
        """No goal: the marker removed, the "add goal" button back."""
        if self.control is not None:
            self.control.remove()
        self.control, self.numbers = None, None
        self.label.content = "no goal"
        self.add_button.visible = True

    def moved_to(self, position) -> tuple[float, ...]:
        """The goal's numbers with x,y,z at ``position`` and the orientation numbers kept."""
        return tuple(float(v) for v in position) + (self.numbers[3:] if self.numbers else ())

    def on_gizmo(self, event) -> None:
        """The gizmo moved: on its release (``event.phase == "end"``) report its position; other phases only drag."""
        if getattr(event, "phase", "end") == "end":
            self.on_release(np.asarray(self.control.position, dtype=np.float64))
