"""Write a trajectory set as a LeRobot dataset (codebase v3.0), with pyarrow.

Each trajectory becomes one episode of L+1 frames: ``observation.state`` is the joint position
q_t, ``action`` the next one q_{t+1} (the last frame repeats its own state), ``timestamp`` is
``frame_index / fps``. The episode's task is its mixture part's name (``meta["label_names"]``)
or else the set's spec. Everything goes into one data file and one episodes file.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from motioncomp.export import layout
from motioncomp.export.atomic_dir import write_dir_atomically
from motioncomp.export.stats import columns_stats, flat_episode_stats
from motioncomp.robot.fr3 import DOF, ROBOT_NAME, load_fr3
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_json
from motioncomp.trajectories import TrajectorySet


FLOAT32_TINY = float(np.finfo(np.float32).tiny)  # timestamps are float32: the period must be a normal float32
FLOAT32_MAX = float(np.finfo(np.float32).max)


def resolve_fps(meta: dict, fps: float | None) -> int | float:
    """``fps`` if given, else 1/``meta["dt"]``; an int when it is a whole number (LeRobot's type for fps)."""
    if fps is None:
        dt = meta.get("dt")
        if not isinstance(dt, (int, float)) or not dt > 0:
            raise MotioncompError("the trajectory set records no control period dt; pass --fps")
        fps = 1.0 / dt
    if not (math.isfinite(fps) and fps > 0 and FLOAT32_TINY <= 1.0 / fps <= FLOAT32_MAX):
        raise MotioncompError(f"--fps must be a positive number whose period 1/fps is a normal float32, got {fps}")
    return int(round(fps)) if abs(fps - round(fps)) < 1e-9 else float(fps)


def joint_names() -> list[str]:
    """The FR3's arm joint names, in the model's order (``fr3_joint1`` ... ``fr3_joint7``)."""
    model = load_fr3()
    return [model.joint(j).name for j in range(DOF)]


def episode_tasks(ts: TrajectorySet) -> tuple[list[str], np.ndarray]:
    """The task texts and each episode's task index: mixture-part names when labelled, else the spec."""
    names = ts.meta.get("label_names") or []
    if ts.label is not None and len(names) > 0 and np.all((ts.label >= 0) & (ts.label < len(names))):
        part = [str(names[i]) for i in np.asarray(ts.label, dtype=np.int64)]
    else:
        part = [str(ts.meta.get("spec") or "motion")] * len(ts)
    tasks = list(dict.fromkeys(part))
    index = {task: i for i, task in enumerate(tasks)}
    return tasks, np.array([index[t] for t in part], dtype=np.int64)


def frame_columns(q: np.ndarray, fps: float, task_of_episode: np.ndarray) -> dict[str, np.ndarray]:
    """The per-frame columns for q (N, T, dof), flattened episode after episode."""
    n, t, dof = q.shape
    q32 = np.asarray(q, dtype=np.float32)
    action = np.concatenate([q32[:, 1:], q32[:, -1:]], axis=1)
    frame_index = np.tile(np.arange(t, dtype=np.int64), n)
    return {
        layout.STATE: q32.reshape(n * t, dof),
        layout.ACTION: action.reshape(n * t, dof),
        "timestamp": (frame_index / fps).astype(np.float32),
        "frame_index": frame_index,
        "episode_index": np.repeat(np.arange(n, dtype=np.int64), t),
        "index": np.arange(n * t, dtype=np.int64),
        "task_index": np.repeat(task_of_episode, t),
    }


def _arrow(values: np.ndarray) -> pa.Array:
    if values.ndim == 2:  # LeRobot's Sequence(length=dof) is a fixed-size list
        return pa.FixedSizeListArray.from_arrays(pa.array(values.reshape(-1)), values.shape[1])
    return pa.array(values)


def data_table(columns: dict[str, np.ndarray]) -> pa.Table:
    """The ``data/`` parquet table: one row per frame, vectors as fixed-size lists."""
    return pa.table({name: _arrow(values) for name, values in columns.items()})


def episodes_table(ts: TrajectorySet, tasks: list[str], task_of_episode: np.ndarray,
                   columns: dict[str, np.ndarray]) -> pa.Table:
    """The ``meta/episodes/`` table: one row per episode with its task, frame range, file and stats."""
    n, t = ts.q.shape[:2]
    starts = np.arange(n + 1, dtype=np.int64) * t
    zeros = np.zeros(n, dtype=np.int64)
    cols: dict[str, pa.Array] = {
        "episode_index": pa.array(np.arange(n, dtype=np.int64)),
        "tasks": pa.array([[tasks[i]] for i in task_of_episode], type=pa.list_(pa.string())),
        "length": pa.array(np.full(n, t, dtype=np.int64)),
        "data/chunk_index": pa.array(zeros), "data/file_index": pa.array(zeros),
        "dataset_from_index": pa.array(starts[:-1]), "dataset_to_index": pa.array(starts[1:]),
        "meta/episodes/chunk_index": pa.array(zeros), "meta/episodes/file_index": pa.array(zeros),
    }
    for name, rows in flat_episode_stats(columns, n).items():
        cols[name] = pa.array(rows, type=pa.list_(pa.int64() if name.endswith("/count") else pa.float64()))
    if ts.label is not None:
        cols[layout.LABEL_COLUMN] = pa.array(np.asarray(ts.label, dtype=np.int64))
    if ts.params is not None:
        params = np.asarray(ts.params, dtype=np.float64).reshape(n, -1)
        cols[layout.PARAMS_COLUMN] = pa.array(list(params), type=pa.list_(pa.float64()))
    return pa.table(cols)


def tasks_table(tasks: list[str]) -> pa.Table:
    """``meta/tasks.parquet``: ``task_index`` and the task text, the text marked as the pandas index
    (LeRobot reads this file with pandas and looks tasks up by index)."""
    pandas_meta = {
        "index_columns": ["task"], "column_indexes": [], "attributes": {},
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64",
             "metadata": None},
            {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object", "metadata": None},
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
    }
    table = pa.table({"task_index": pa.array(np.arange(len(tasks), dtype=np.int64)), "task": pa.array(tasks)})
    return table.replace_schema_metadata({"pandas": json.dumps(pandas_meta)})


def info_dict(n: int, frames: int, n_tasks: int, fps: int | float, robot_type: str, names: list[str]) -> dict:
    """``meta/info.json`` for a dataset of ``n`` episodes, ``frames`` frames in all, without videos."""
    return {
        "codebase_version": layout.CODEBASE_VERSION, "robot_type": robot_type,
        "total_episodes": n, "total_frames": frames, "total_tasks": n_tasks,
        "chunks_size": layout.CHUNKS_SIZE, "data_files_size_in_mb": layout.DATA_FILES_SIZE_IN_MB,
        "video_files_size_in_mb": layout.VIDEO_FILES_SIZE_IN_MB, "fps": fps, "splits": {"train": f"0:{n}"},
        "data_path": layout.DATA_PATH, "video_path": None, "features": layout.features(names),
    }


def _build(root: Path, ts: TrajectorySet, fps: int | float, robot_type: str) -> None:
    tasks, task_of_episode = episode_tasks(ts)
    columns = frame_columns(ts.q, fps, task_of_episode)
    names = joint_names()
    for rel, table in ((layout.DATA_PATH, data_table(columns)),
                       (layout.EPISODES_PATH, episodes_table(ts, tasks, task_of_episode, columns))):
        path = root / rel.format(chunk_index=0, file_index=0)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(table, path, row_group_size=ts.q.shape[1])  # one row group per episode, as LeRobot's
    pq.write_table(tasks_table(tasks), root / layout.TASKS_PATH)
    atomic_write_json(root / layout.STATS_PATH, columns_stats(columns))
    atomic_write_json(root / layout.MOTIONCOMP_META_PATH, ts.meta)
    n, t = ts.q.shape[:2]
    atomic_write_json(root / layout.INFO_PATH, info_dict(n, n * t, len(tasks), fps, robot_type, names))


def write_lerobot(ts: TrajectorySet, out: Path, *, fps: float | None = None, overwrite: bool = False) -> Path:
    """Write ``ts`` as a LeRobot v3.0 dataset directory at ``out``, atomically.

    ``fps`` defaults to 1/``ts.meta["dt"]``. An existing ``out`` is refused unless ``overwrite``,
    and only an earlier LeRobot dataset (or an empty directory) is ever replaced.
    """
    q = np.asarray(ts.q)
    if q.ndim != 3 or q.shape[2] != DOF or q.shape[0] == 0 or q.shape[1] < 1:
        raise MotioncompError(f"LeRobot export needs FR3 joint trajectories of shape (N>0, L+1, {DOF}), got {q.shape}")
    rate = resolve_fps(ts.meta, fps)
    robot = ts.meta.get("robot")
    robot_type = str((robot.get("name") if isinstance(robot, dict) else robot) or ROBOT_NAME)
    return write_dir_atomically(Path(out), lambda root: _build(root, ts, rate, robot_type), overwrite=overwrite,
                                replaceable=layout.is_lerobot_dir, what="a LeRobot dataset")
