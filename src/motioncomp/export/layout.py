"""The LeRobot dataset layout (codebase v3.0) that the exporter writes and the reader accepts.

Paths and defaults follow ``lerobot.datasets.utils`` (``INFO_PATH``, ``DEFAULT_DATA_PATH``,
``DEFAULT_EPISODES_PATH``, ...). One frame is one joint state; an episode is one trajectory.
"""

from __future__ import annotations

import json
from pathlib import Path

CODEBASE_VERSION = "v3.0"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
EPISODES_DIR = "meta/episodes"
DATA_DIR = "data"
CHUNK_FILE_PATTERN = "chunk-{chunk_index:03d}/file-{file_index:03d}"
DATA_PATH = DATA_DIR + "/" + CHUNK_FILE_PATTERN + ".parquet"
EPISODES_PATH = EPISODES_DIR + "/" + CHUNK_FILE_PATTERN + ".parquet"
# Not part of LeRobot's layout (its loader ignores it): the trajectory set's own metadata, for the round trip.
MOTIONCOMP_META_PATH = "meta/motioncomp.json"
INFO_LIMIT = 16 << 20  # bytes read at most of info.json or motioncomp.json (ours are a few kB)
# Columns of the episodes table that LeRobot ignores, for the round trip.
LABEL_COLUMN = "motioncomp/label"
PARAMS_COLUMN = "motioncomp/params"

CHUNKS_SIZE = 1000  # LeRobot's DEFAULT_CHUNK_SIZE: files per chunk folder
DATA_FILES_SIZE_IN_MB = 100  # LeRobot's DEFAULT_DATA_FILE_SIZE_IN_MB
VIDEO_FILES_SIZE_IN_MB = 200  # LeRobot's DEFAULT_VIDEO_FILE_SIZE_IN_MB

STATE = "observation.state"
ACTION = "action"
# LeRobot's DEFAULT_FEATURES: one scalar per frame, filled in by its recorder.
SCALAR_FEATURES = {
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}


def features(joint_names: list[str]) -> dict[str, dict]:
    """The ``features`` object of ``info.json``: joint-position state and action, then the scalar columns."""
    vector = {"dtype": "float32", "shape": [len(joint_names)], "names": list(joint_names)}
    out = {STATE: dict(vector), ACTION: dict(vector, names=list(joint_names))}
    out.update({name: {"dtype": dtype, "shape": [1], "names": None} for name, dtype in SCALAR_FEATURES.items()})
    return out


def is_lerobot_dir(path: Path) -> bool:
    """Whether ``path`` is a directory holding a LeRobot dataset (a readable ``meta/info.json`` with
    ``codebase_version`` and ``features``)."""
    info = Path(path) / INFO_PATH
    if not info.is_file():
        return False
    try:
        obj = json.loads(info.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError, OSError):
        return False
    return isinstance(obj, dict) and "codebase_version" in obj and isinstance(obj.get("features"), dict)
