"""The execution record file (``OUT.npz``) and ``execute_file``, which runs a trajectory file end to end."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from motioncomp.execution.execute import SCALARS, ExecutionResult, execute_trajectories, summarize
from motioncomp.execution.simulate import SETTLE_S
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_save_npz, atomic_write_json
from motioncomp.scene import Scene, check_start, load_scene, scene_to_dict
from motioncomp.trajectories import load_trajectories


def save_result(path: Path, result: ExecutionResult, meta: dict | None = None) -> None:
    """Write ``result`` to the ``.npz`` at ``path`` atomically (records, padded streams, lengths, meta JSON)."""
    info = {"dt": result.dt, "speed": result.speed, "settle_s": result.settle_s, **(meta or {})}
    atomic_save_npz(Path(path), **result.records, q_cmd=result.q_cmd, q_sim=result.q_sim, length=result.length,
                    meta=np.array(json.dumps(info)))


def load_result(path: Path) -> ExecutionResult:
    """Read an execution record file written by ``save_result``; one-line errors if missing or corrupt."""
    path = Path(path)
    if not path.is_file():
        raise MotioncompError(f"execution record not found: {path}")
    try:
        with np.load(path, allow_pickle=False) as z:
            keys = SCALARS + ("peak_torque", "reasons")
            # records written before scenes existed have no obstacle_collision: none was possible
            records = {k: z[k] if k in z or k != "obstacle_collision" else np.zeros(len(z["length"]), dtype=bool)
                       for k in keys}
            q_cmd, q_sim, length, meta = z["q_cmd"], z["q_sim"], z["length"], json.loads(str(z["meta"]))
    except (KeyError, zipfile.BadZipFile, ValueError, OSError, EOFError, json.JSONDecodeError) as e:
        raise MotioncompError(f"{path} is not an execution record: {type(e).__name__}: {e}") from None
    return ExecutionResult(records, q_cmd, q_sim, length, float(meta["dt"]), float(meta["speed"]),
                           float(meta["settle_s"]), 0.0)


def execute_file(input: Path, out: Path, speed: float = 1.0, json_path: Path | None = None,
                 settle_s: float = SETTLE_S, limit_jerk: bool = True, overwrite: bool = False,
                 progress: bool = False, scene_file: Path | None = None, scene: Scene | None = None) -> dict:
    """Execute every trajectory of the set at ``input`` in physics; write records to ``out`` (.npz) and
    the summary to ``json_path``; return the summary. Refuses an existing ``out`` unless ``overwrite``.
    ``scene_file``: run in that scene (docs/scenes.md), or in ``scene`` when given; refused when an obstacle touches
    a start state."""
    out = Path(out)
    if out.suffix != ".npz":
        raise MotioncompError(f"--out must be a .npz file, got {out}")
    for target in (out, json_path):
        if target is not None and Path(target).exists() and not overwrite:
            raise MotioncompError(f"{target} exists; pass --overwrite to replace it")
    if scene is None and scene_file is not None:
        scene = load_scene(scene_file)
    ts = load_trajectories(input)
    if scene is not None:
        check_start(scene, ts.q[:, 0])
    result = execute_trajectories(ts.q, speed=speed, settle_s=settle_s, limit_jerk=limit_jerk, progress=progress,
                                  scene=scene)
    where = {} if scene is None else {"scene": scene_to_dict(scene)}
    summary = {"input": str(input), **where, **summarize(result)}
    save_result(out, result, {"input": str(input), "spec": ts.meta.get("spec"), "limit_jerk": limit_jerk, **where})
    if json_path is not None:
        atomic_write_json(Path(json_path), summary)
    return summary
