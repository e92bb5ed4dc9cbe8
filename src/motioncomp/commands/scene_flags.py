"""The scene flags of the analysis commands (``plot``, ``evaluate``, ``execute``): ``--scene FILE``, ``--obstacle``
(repeatable) and ``--table Z``, parsed as ``sample`` and ``compose`` parse them
(:func:`motioncomp.scene.scene_from_args`). The scene replaces the one a trajectory set records: ``plot`` draws
it, ``evaluate`` judges both sets in it, ``execute`` runs the motions in it."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from motioncomp.scene import Scene, scene_from_args, scene_to_dict


def flags_scene(scene_file: Path | None = None, obstacles: Sequence[str] = (), table: float | None = None
                ) -> Scene | None:
    """The scene of the flags (one-line errors for a bad file or string), or None when they give none."""
    scene = scene_from_args(scene_file, obstacles, table)
    return None if scene.empty else scene


def scene_meta(scene: Scene) -> dict:
    """A trajectory set's ``meta`` that records ``scene`` as constrained samples do (``constraints.scene``)."""
    return {"constraints": {"scene": scene_to_dict(scene)}}


def evaluate_in_scene(a: Path, b: Path, scene: Scene | None = None, *, json: Path | None = None, **kwargs) -> dict:
    """:func:`motioncomp.commands.workflows.evaluate_files`; with a ``scene``, ``result["scene"]`` holds both sets'
    collision rate, clearances and the referee's collision-free fraction in it
    (:func:`motioncomp.commands.scenes.scene_summary`), in place of the scenes the sets record, and is written to
    ``json`` with the rest."""
    from motioncomp.commands.scenes import scene_summary
    from motioncomp.commands.workflows import evaluate_files
    from motioncomp.metrics.evaluate import write_evaluation
    from motioncomp.trajectories import load_trajectories

    result = evaluate_files(a, b, json=json if scene is None else None, **kwargs)
    if scene is None:
        return result
    meta = scene_meta(scene)
    result["scene"] = {k: scene_summary(meta, load_trajectories(p).q) for k, p in zip("ab", (a, b))}
    if json is not None:
        write_evaluation(json, result)
    return result


def format_result(result: dict) -> str:
    """``evaluate``'s terminal output: :func:`motioncomp.metrics.evaluate.format_evaluation` and a line per set of
    its scene summary (:func:`motioncomp.commands.scenes.format_scene_summary`)."""
    from motioncomp.commands.scenes import format_scene_summary
    from motioncomp.metrics.evaluate import format_evaluation

    scenes = [format_scene_summary(name, s) for name, s in result.get("scene", {}).items()]
    return "\n".join([format_evaluation(result), *scenes])
