"""Read a LeRobot dataset (codebase v3.x) back as a trajectory set.

Each episode's ``observation.state`` frames, in ``frame_index`` order, are its joint trajectory q
(cast from float32 to float64); the end-effector path is recomputed by forward kinematics.
An export of this package also brings back the labels, parameters and metadata it stored.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from motioncomp.export import layout
from motioncomp.export.lerobot_columns import check_totals, index_column, state_shape, vector_column
from motioncomp.robot.fr3 import DOF
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import read_json
from motioncomp.trajectories import TrajectorySet


def _read_tables(root: Path, folder: str, columns: list[str] | None = None) -> pa.Table:
    files = sorted((root / folder).glob("*/*.parquet"))
    if not files:
        raise MotioncompError(f"LeRobot dataset {root} has no parquet files under {folder}/")
    try:
        return pa.concat_tables([pq.read_table(f, columns=columns) for f in files], promote_options="default")
    except (pa.ArrowException, OSError) as e:
        raise MotioncompError(f"corrupt LeRobot dataset {root}: {str(e).splitlines()[0]}") from None


def _episodes_q(root: Path, dof: int) -> tuple[np.ndarray, np.ndarray]:
    """q (N, T, dof) and the task index of each episode, in episode order."""
    table = _read_tables(root, layout.DATA_DIR, [layout.STATE, "episode_index", "frame_index", "task_index"])
    if table.num_rows == 0:
        raise MotioncompError(f"LeRobot dataset {root} has no frames")
    episode = index_column(table, "episode_index", root)
    frame = index_column(table, "frame_index", root)
    order = np.lexsort((frame, episode))
    episode, frame = episode[order], frame[order]
    state = vector_column(table, layout.STATE, dof, root)[order]
    ids, starts, lengths = np.unique(episode, return_index=True, return_counts=True)
    if np.any(lengths != lengths[0]):
        raise MotioncompError(f"LeRobot dataset {root}: episodes have different lengths "
                              f"({lengths.min()} to {lengths.max()} frames); a trajectory set needs one length")
    if np.any(frame.reshape(len(ids), -1) != np.arange(lengths[0])):
        raise MotioncompError(f"LeRobot dataset {root}: frame_index is not 0..length-1 in every episode")
    task = index_column(table, "task_index", root)[order][starts]
    return state.reshape(len(ids), lengths[0], dof), task


def _task_texts(root: Path) -> list[str]:
    path = root / layout.TASKS_PATH
    if not path.is_file():
        return []
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError) as e:
        raise MotioncompError(f"corrupt LeRobot tasks file {path}: not readable as parquet ({type(e).__name__})") from None
    text = [c for c in table.column_names if c != "task_index"]
    if "task_index" not in table.column_names or len(text) != 1:
        raise MotioncompError(f"{path}: expected the columns task_index and the task text, got {table.column_names}")
    order = np.argsort(index_column(table, "task_index", path))
    return [str(table.column(text[0])[int(i)].as_py()) for i in order]


def _episode_extras(root: Path, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The labels and parameters an export of this package stored in its episodes table, if any."""
    table = _read_tables(root, layout.EPISODES_DIR)
    if table.num_rows != n:
        raise MotioncompError(f"LeRobot dataset {root}: {table.num_rows} episode rows for {n} episodes")
    table = table.take(np.argsort(index_column(table, "episode_index", root)))
    label = params = None
    if layout.LABEL_COLUMN in table.column_names:
        label = table.column(layout.LABEL_COLUMN).to_numpy()
    if layout.PARAMS_COLUMN in table.column_names:
        params = vector_column(table, layout.PARAMS_COLUMN, None, root)
    return label, params


def read_lerobot(path: Path) -> TrajectorySet:
    """Load a LeRobot v3.x dataset directory as a :class:`TrajectorySet` (q, ee by FK, label, params, meta).

    Episodes must share one length. Without this package's own metadata the labels are the task
    indices and ``meta`` records the robot type, dt = 1/fps, L, and the task texts as ``label_names``.
    """
    from motioncomp.robot.kinematics import default_fk

    root = Path(path)
    if not (root / layout.INFO_PATH).is_file():
        raise MotioncompError(f"{root} is not a LeRobot dataset (no {layout.INFO_PATH})")
    info = read_json(root / layout.INFO_PATH, layout.INFO_LIMIT, "LeRobot info.json")
    if not (isinstance(info, dict) and "codebase_version" in info and isinstance(info.get("features"), dict)):
        raise MotioncompError(f"LeRobot dataset {root}: {layout.INFO_PATH} must be an object with "
                              "'codebase_version' and a 'features' object")
    version = str(info.get("codebase_version"))
    if not version.startswith("v3."):
        raise MotioncompError(f"{root}: LeRobot codebase {version} is not supported (v3.x only)")
    shape = state_shape(info, layout.STATE, root)
    if shape != [DOF]:
        raise MotioncompError(f"{root}: '{layout.STATE}' has shape {shape}; FR3 joint positions need [{DOF}]")
    q, task = _episodes_q(root, DOF)
    check_totals(info, q.shape[0], q.shape[0] * q.shape[1], root)
    label, params = _episode_extras(root, len(q))
    meta_path = root / layout.MOTIONCOMP_META_PATH
    if meta_path.is_file():
        meta = read_json(meta_path, layout.INFO_LIMIT, "LeRobot motioncomp.json")
    else:
        label = task.astype(np.int64)
        fps = info.get("fps")
        numeric = isinstance(fps, (int, float)) and not isinstance(fps, bool)  # JSON true is Python's 1
        if fps is not None and not (numeric and math.isfinite(fps) and fps > 0):
            raise MotioncompError(f"LeRobot dataset {root}: {layout.INFO_PATH} 'fps' must be a positive number, "
                                  f"got {json.dumps(fps)}")
        dt = None if fps is None else 1.0 / fps
        names = _task_texts(root)
        if names and label.max() >= len(names):
            raise MotioncompError(f"LeRobot dataset {root}: task_index {label.max()} is not in "
                                  f"{layout.TASKS_PATH} ({len(names)} tasks)")
        meta = {"robot": info.get("robot_type"), "dt": dt, "L": q.shape[1] - 1,
                "n": len(q), "label_names": names, "source": f"LeRobot dataset {root}"}
    return TrajectorySet(q=q, ee=np.asarray(default_fk().ee(q), dtype=np.float64), label=label,
                         params=params, meta=meta)
