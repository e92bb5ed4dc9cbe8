"""Readers of demonstrations recorded elsewhere: timestamped joint-state episodes from LeRobot, CSV or .npz.

Each reader returns a list of episodes, each ``(t (K,), q (K, dof))`` in recording order, and a
dict describing the source. Only their shape is checked here; :mod:`motioncomp.export.demos`
checks times and values, resamples and writes.

- ``lerobot``: a LeRobot dataset (codebase v3.x): the ``state_key`` column (default
  ``observation.state``) of ``data/*/*.parquet``, per ``episode_index`` in ``frame_index`` order,
  timed by ``timestamp`` (else ``frame_index / fps``).
- ``csv``: a header row, then one row per frame: an ``episode`` column, a time column (``t``,
  ``time`` or ``timestamp``, seconds) and the joint positions [rad] in the remaining columns, in order.
- ``npz``: ``state_key`` (default ``q``) of shape (N, K, dof) or (K, dof), and optionally ``t``
  ((N, K) or (K,), seconds) or a scalar ``dt``; without either, times are the frame indices.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from motioncomp.export import layout
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import read_json

Episode = tuple[np.ndarray, np.ndarray]
TIME_COLUMNS = ("t", "time", "timestamp")
DEFAULT_STATE_KEY = {"lerobot": layout.STATE, "npz": "q", "csv": None}


def _missing_key(key: str, where: Path, keys) -> MotioncompError:
    return MotioncompError(f"{where} has no state key '{key}' (it has: {', '.join(sorted(keys))})")


def read_lerobot_episodes(root: Path, state_key: str) -> tuple[list[Episode], dict]:
    """The episodes of the LeRobot dataset at ``root`` from its ``state_key`` column."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not layout.is_lerobot_dir(root):
        raise MotioncompError(f"{root} is not a LeRobot dataset (no readable {layout.INFO_PATH})")
    info = read_json(root / layout.INFO_PATH)
    if not str(info.get("codebase_version")).startswith("v3."):
        raise MotioncompError(f"{root}: LeRobot codebase {info.get('codebase_version')} is not supported (v3.x only)")
    if state_key not in info["features"]:
        raise _missing_key(state_key, root, info["features"])
    files = sorted((root / layout.DATA_DIR).glob("*/*.parquet"))
    if not files:
        raise MotioncompError(f"LeRobot dataset {root} has no parquet files under {layout.DATA_DIR}/")
    try:
        table = pa.concat_tables([pq.read_table(f) for f in files], promote_options="default")
    except (pa.ArrowException, OSError) as e:
        raise MotioncompError(f"corrupt LeRobot dataset {root}: {str(e).splitlines()[0]}") from None
    for name in (state_key, "episode_index", "frame_index"):
        if name not in table.column_names:
            raise _missing_key(name, root, table.column_names)
    state = np.array(table.column(state_key).to_pylist(), dtype=np.float64)
    if state.ndim != 2:
        raise MotioncompError(f"{root}: '{state_key}' is not a fixed-length vector per frame")
    episode, frame = table.column("episode_index").to_numpy(), table.column("frame_index").to_numpy()
    fps = info.get("fps")
    if "timestamp" in table.column_names:
        t = table.column("timestamp").to_numpy().astype(np.float64)
    elif isinstance(fps, (int, float)) and fps > 0:
        t = frame / float(fps)
    else:
        raise MotioncompError(f"{root}: no timestamp column and no fps in {layout.INFO_PATH}")
    episodes = []
    for e in np.unique(episode):
        rows = np.flatnonzero(episode == e)
        rows = rows[np.argsort(frame[rows], kind="stable")]
        episodes.append((t[rows], state[rows]))
    return episodes, {"format": "lerobot", "state_key": state_key, "robot_type": info.get("robot_type"), "fps": fps}


def read_csv_episodes(path: Path) -> tuple[list[Episode], dict]:
    """The episodes of a CSV of timestamped joint positions with an ``episode`` column."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise MotioncompError(f"{path}: expected a header row and at least one frame")
    header = [h.strip() for h in rows[0]]
    time_col = next((h for h in header if h.lower() in TIME_COLUMNS), None)
    if "episode" not in header or time_col is None:
        raise MotioncompError(f"{path}: needs an 'episode' column and a time column ({', '.join(TIME_COLUMNS)}); "
                              f"it has: {', '.join(header)}")
    joints = [h for h in header if h not in ("episode", time_col)]
    try:
        values = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=np.float64)
    except ValueError as e:
        raise MotioncompError(f"{path}: not a number: {e}") from None
    if values.shape[1:] != (len(header),):
        raise MotioncompError(f"{path}: every row needs {len(header)} values")
    episode, t = values[:, header.index("episode")], values[:, header.index(time_col)]
    q = values[:, [header.index(j) for j in joints]]
    order = list(dict.fromkeys(episode.tolist()))  # episodes in order of first appearance; rows in file order
    return ([(t[episode == e], q[episode == e]) for e in order],
            {"format": "csv", "time_column": time_col, "joint_columns": joints})


def read_npz_episodes(path: Path, state_key: str) -> tuple[list[Episode], dict]:
    """The episodes of an .npz of joint trajectories (see the module docstring)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: np.asarray(z[k]) for k in z.files}
    except (OSError, ValueError) as e:
        raise MotioncompError(f"cannot read {path}: {e}") from None
    if state_key not in arrays:
        raise _missing_key(state_key, path, arrays)
    q = arrays[state_key].astype(np.float64)
    q = q[None] if q.ndim == 2 else q
    if q.ndim != 3:
        raise MotioncompError(f"{path}: '{state_key}' must have shape (N, K, dof) or (K, dof), got {q.shape}")
    if "t" in arrays:
        t = np.broadcast_to(arrays["t"].astype(np.float64), q.shape[:2])
    else:
        dt = float(arrays["dt"]) if "dt" in arrays else 1.0
        t = np.broadcast_to(np.arange(q.shape[1]) * dt, q.shape[:2])
    return [(t[i], q[i]) for i in range(len(q))], {"format": "npz", "state_key": state_key}


def read_episodes(source: Path, fmt: str, state_key: str | None = None) -> tuple[list[Episode], dict]:
    """The episodes of ``source`` in format ``fmt`` (lerobot, csv, npz), with ``state_key`` or the format's default."""
    source = Path(source)
    if not source.exists():
        raise MotioncompError(f"not found: {source}")
    if fmt == "csv":
        if state_key is not None:
            raise MotioncompError("--state-key does not apply to CSV (the joint columns are all but episode and time)")
        return read_csv_episodes(source)
    key = state_key or DEFAULT_STATE_KEY[fmt]
    return read_lerobot_episodes(source, key) if fmt == "lerobot" else read_npz_episodes(source, key)


def detect_format(source: Path) -> str:
    """lerobot for a LeRobot dataset directory, csv or npz by suffix; one-line error otherwise."""
    source = Path(source)
    if source.is_dir():
        if layout.is_lerobot_dir(source):
            return "lerobot"
        raise MotioncompError(f"{source} is a directory but not a LeRobot dataset (no {layout.INFO_PATH}); pass --format")
    if source.suffix in (".csv", ".npz"):
        return source.suffix[1:]
    raise MotioncompError(f"cannot tell the format of {source}: pass --format lerobot, csv or npz")
