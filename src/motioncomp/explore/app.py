"""The explorer's GUI on a viser server: controls -> requests -> the latest-only worker -> the scene.

Every control change submits a fresh :class:`~motioncomp.explore.engine.Request`; the worker
computes only the newest, and its result redraws the paths and the status line (which shows a
digest of the drawn paths, so a test can see them change). A playback thread moves the arm
along the selected composed sample in real time. With constraints (``explore --scene``), the scene's
obstacles can be dragged and resized (:mod:`motioncomp.explore.obstacles`): each release resamples with
the constraint experts at the new place, and "Save scene" writes the scene as it stands. The goal marker
(:mod:`motioncomp.explore.goal`; ``explore --goal`` or "add goal") is dragged the same way: its release re-solves
the IK goal and resamples; a refused goal shows its error and the marker goes back.
"""

from __future__ import annotations

import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from motioncomp.commands.scenes import ConstraintRequest
from motioncomp.explore.engine import START_KINDS, Engine, Request, Result, Start, home_qpos, joint_limits, load_fr3
from motioncomp.explore.goal import GoalView, median_end, placed_goal, with_goal_numbers
from motioncomp.explore.obstacles import SceneView
from motioncomp.explore.saving import save_request, save_scene_file
from motioncomp.explore.scene import PARENT_COLORS, RobotView, draw_paths, faded
from motioncomp.explore.status import refused_text, status_text
from motioncomp.explore.worker import LatestWorker
from motioncomp.runtime.errors import MotioncompError
from motioncomp.scene import Scene

DEFAULT_STEPS = 10  # respaced ddpm levels: a fraction of T, fast enough for a live slider
DEFAULT_N = 16
WEIGHT_RANGE = (-1.0, 2.0)  # the weight sliders' range
FPS = 30.0
END_PAUSE_S = 0.7  # the arm rests at the end of a sample before replaying it


class ExplorerApp:
    """The GUI and scene of one explorer on ``server`` for ``engine``'s policies."""

    def __init__(self, server, engine: Engine, out: Path = Path("composed.npz"), save_dir: Path = Path("."),
                 constraints=None):
        self.server = server
        self.engine = engine
        self.save_dir = Path(save_dir)
        self.constraints = constraints  # a ConstraintRequest; its scene is what the SceneView shows and moves
        self.scene_view: SceneView | None = None
        self.result: Result | None = None
        self.error: str | None = None
        self._build_scene()
        self._build_controls(out)
        self.worker: LatestWorker[Request, Result] = LatestWorker(engine.compose, self._show, self._fail)
        self._stop = threading.Event()
        self._player = threading.Thread(target=self._play, name="explore-player", daemon=True)
        self._player.start()

    def _build_scene(self) -> None:
        scene = self.server.scene
        scene.set_up_direction("+z")
        scene.configure_default_lights(cast_shadow=False)
        scene.add_grid("/floor", width=1.6, height=1.6, cell_size=0.1, section_size=0.5, position=(0.3, 0.0, 0.0))
        self.robot = RobotView(self.server, load_fr3())
        self.robot.set_q(home_qpos())
        self.server.initial_camera.position = (1.1, -0.5, 0.78)
        self.server.initial_camera.look_at = (0.4, 0.0, 0.42)
        if self.constraints is not None:
            self.scene_view = SceneView(self.server, self.constraints.scene, self.submit)
        self.constraints, numbers = with_goal_numbers(self.constraints)
        self.goal_view = GoalView(self.server, numbers, self.move_goal, self.add_goal)

    def _build_controls(self, out: Path) -> None:
        gui, e = self.server.gui, self.engine
        with gui.add_folder("Composition"):
            self.weights = [gui.add_slider(f"w {name}"[:28], min=WEIGHT_RANGE[0], max=WEIGHT_RANGE[1], step=0.05,
                                           initial_value=1.0)
                            for name in e.names]
            self.mode = gui.add_dropdown("mode", ("blend", "product"), initial_value="blend")
        with gui.add_folder("Sampler"):
            self.sampler = gui.add_dropdown("sampler", e.samplers, initial_value="ddpm")
            self.steps = gui.add_slider("steps", min=1, max=e.levels, step=1, initial_value=min(DEFAULT_STEPS, e.levels))
            self.n = gui.add_number("samples", initial_value=DEFAULT_N, min=1, max=256, step=1)
            self.seed = gui.add_number("seed", initial_value=0, min=0, max=2**31 - 1, step=1)
        with gui.add_folder("Initial state"):
            self.start = gui.add_dropdown("start", START_KINDS, initial_value="home")
            self.dataset = gui.add_text("dataset", initial_value=str(e.dataset or ""))
            lo, hi = joint_limits()
            self.joints = [gui.add_slider(f"q{j + 1}", min=float(lo[j]), max=float(hi[j]), step=0.01,
                                          initial_value=float(round(q, 2))) for j, q in enumerate(home_qpos())]
        with gui.add_folder("Playback"):
            self.selected = gui.add_slider("sample", min=0, max=max(DEFAULT_N - 1, 1), step=1, initial_value=0)
            self.playing = gui.add_checkbox("play", initial_value=True)
        with gui.add_folder("Save"):
            self.out = gui.add_text("file", initial_value=str(out))
            self.overwrite = gui.add_checkbox("overwrite existing", initial_value=False)
            self.save_button = gui.add_button("Save trajectories")
            if self.scene_view is not None:
                self.scene_out = gui.add_text("scene file", initial_value="scene.json")
                self.save_scene_button = gui.add_button("Save scene")
                self.save_scene_button.on_click(lambda _: self.save_scene())
            self.command = gui.add_markdown("")
        legend = " · ".join(f"<span style='color:rgb{faded(PARENT_COLORS[i % len(PARENT_COLORS)], 0.2)}'>"
                            f"{name}</span>" for i, name in enumerate(e.names))
        gui.add_markdown(f"Paths: <b style='color:rgb(230,110,0)'>composed</b>, parents (faded): {legend}")
        self.status = gui.add_markdown("paths digest: (computing)")
        for control in (*self.weights, self.mode, self.sampler, self.steps, self.n, self.seed, self.start,
                        self.dataset, *self.joints):
            control.on_update(lambda _: self.submit())
        self.selected.on_update(lambda _: self._redraw())
        self.save_button.on_click(lambda _: self.save())
        self._show_start_controls()

    def _show_start_controls(self) -> None:
        kind = self.start.value
        self.dataset.visible = kind == "dataset"
        for s in self.joints:
            s.visible = kind == "joints"

    def request(self) -> Request:
        """The request the controls describe now."""
        kind = self.start.value
        start = Start(kind, dataset=(self.dataset.value.strip() or None) if kind == "dataset" else None,
                      joints=tuple(round(float(s.value), 6) for s in self.joints) if kind == "joints" else None)
        constraints = self.constraints
        if self.scene_view is not None:
            constraints = replace(constraints, scene=self.scene_view.scene())
        numbers = None if constraints is None or constraints.goal is None else self.goal_view.numbers
        return Request(weights=tuple(round(float(w.value), 6) for w in self.weights), mode=self.mode.value,
                       sampler=self.sampler.value, steps=int(round(self.steps.value)), n=int(self.n.value),
                       seed=int(self.seed.value), start=start, constraints=constraints, goal_numbers=numbers)

    def submit(self) -> int:
        """Queue the controls' current request (replacing any not yet started)."""
        self._show_start_controls()
        return self.worker.submit(self.request())

    def scene(self) -> Scene:
        """The scene as the gizmos have it now (empty without constraints)."""
        if self.scene_view is not None:
            return self.scene_view.scene()
        return Scene() if self.constraints is None else self.constraints.scene

    def move_goal(self, position) -> bool:
        """Put the goal at ``position`` (x,y,z; its orientation kept) and resample. A goal below the floor or the
        table, inside an obstacle or out of reach is refused: its error in the status, the marker back, the
        samples shown kept. Returns whether the goal moved."""
        numbers = self.goal_view.moved_to(position)
        base = self.constraints or ConstraintRequest(Scene(), None, 1.0)
        try:
            constraints = placed_goal(base, numbers, self.scene())
        except MotioncompError as e:  # shown in one line, the server keeps running
            self._refuse(str(e), self.goal_view.numbers if base.goal is not None else None)
            return False
        self.constraints = constraints
        self.goal_view.place(numbers)
        self.submit()
        return True

    def add_goal(self) -> bool:
        """The "add goal" button: a goal at the shown samples' median end point (nothing before the first result)."""
        return self.result is not None and self.move_goal(median_end(self.result.composed.ee))

    def _refuse(self, error: str, numbers) -> None:
        """Show ``error`` over the shown samples and put the goal marker at ``numbers`` (None: no goal)."""
        self.error = error.splitlines()[0] if error else "refused"
        self.status.content = refused_text(self.error, self.result)
        if numbers is None:
            self.goal_view.clear()
        else:
            self.goal_view.place(numbers)

    def _show(self, seq: int, req: Request, result: Result) -> None:
        self.result, self.error = result, None
        self.selected.max = max(req.n - 1, 1)
        if self.selected.value > req.n - 1:
            self.selected.value = 0
        self._redraw()
        self.status.content = status_text(result)

    def _fail(self, seq: int, req: Request, error: BaseException) -> None:
        """A request failed (e.g. its goal is out of reach): the error over the shown samples, and the goal back at
        theirs unless the marker has moved on since."""
        shown = None if self.result is None else self.result.request
        numbers = self.goal_view.numbers
        if shown is not None and req.goal_numbers != shown.goal_numbers and numbers == req.goal_numbers:
            numbers, goal = shown.goal_numbers, shown.constraints
            self.constraints = replace(self.constraints, goal=None if goal is None else goal.goal,
                                       goal_rotation=None if goal is None else goal.goal_rotation)
        self._refuse(str(error) or type(error).__name__, numbers)

    def _redraw(self) -> None:
        r = self.result
        if r is not None:
            draw_paths(self.server, r.composed.ee, [p.ee for p in r.parents], int(self.selected.value))

    def save(self) -> str | None:
        """Save the shown composition's samples to the file named in the GUI, under the save directory (an
        existing file only with "overwrite existing" ticked, which then unticks); shows and returns the command."""
        if self.result is None:
            return None
        try:
            out, cmd = save_request(self.engine, self.result.request, self.save_dir,
                                    self.out.value.strip() or "composed.npz", overwrite=bool(self.overwrite.value))
        except Exception as e:  # shown in the GUI, the server keeps running
            self.command.content = f"**save failed:** {str(e).splitlines()[0] if str(e) else type(e).__name__}"
            return None
        self.overwrite.value = False  # each replacement is confirmed anew
        self.command.content = f"Saved {out}. Reproduce with:\n\n```\n{cmd}\n```"
        return cmd

    def save_scene(self) -> Path | None:
        """Write the scene as the gizmos have it to the "scene file" under the save directory (an existing file only
        with "overwrite existing" ticked); shows and returns the path."""
        if self.scene_view is None:
            return None
        try:
            out = save_scene_file(self.save_dir, self.scene_out.value.strip() or "scene.json",
                                  self.scene_view.scene(), overwrite=bool(self.overwrite.value))
        except Exception as e:  # shown in the GUI, the server keeps running
            self.command.content = f"**save failed:** {str(e).splitlines()[0] if str(e) else type(e).__name__}"
            return None
        self.overwrite.value = False
        self.command.content = f"Saved the scene to {out}."
        return out

    def frame(self, t: float) -> np.ndarray | None:
        """Joint vector of the selected sample ``t`` seconds into its replay (linear between steps)."""
        r = self.result
        if r is None:
            return None
        q = r.composed.q[min(int(self.selected.value), len(r.composed.q) - 1)]
        dt = self.engine.dt
        period = dt * (len(q) - 1) + END_PAUSE_S
        s = min((t % period) / dt, len(q) - 1)
        i = min(int(s), len(q) - 2)
        return q[i] + (s - i) * (q[i + 1] - q[i])

    def _play(self) -> None:
        t0 = time.perf_counter()
        while not self._stop.wait(1.0 / FPS):
            if self.playing.value and (q := self.frame(time.perf_counter() - t0)) is not None:
                self.robot.set_q(q)

    def close(self) -> None:
        """Stop the worker and the playback thread."""
        self._stop.set()
        self.worker.stop()
        self._player.join(timeout=2.0)
