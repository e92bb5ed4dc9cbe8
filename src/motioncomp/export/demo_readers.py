"""Readers of demonstrations recorded elsewhere: timestamped joint-state episodes from LeRobot, CSV or .npz.

Each reader returns a list of episodes, each ``(t (K,), q (K, dof))`` in recording order, and a
dict describing the source. Only their shape is checked here; :mod:`motioncomp.export.demos`
checks times and values, resamples and writes.

- ``lerobot``: a LeRobot dataset (codebase v3.x): the ``state_key`` column (default
  ``observation.state``) of ``data/*/*.parquet``, per ``episode_index`` in ``frame_index`` order,
  timed by ``timestamp`` (else ``frame_index / fps``).
- ``csv``: a delimited text file (or a directory of them, one recording per file) with a header
  row: a time column, the 7 joint positions and an optional episode column, found by
  :mod:`motioncomp.export.recording` (delimiters, comments, units and column choice).
- ``npz``: ``state_key`` (default ``q``) of shape (N, K, dof) or (K, dof), and optionally ``t``
  ((N, K) or (K,), seconds) or a scalar ``dt`` (or, in a motioncomp trajectory file, the ``dt`` of
  its ``meta``); without any, times are the frame indices.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from motioncomp.export import layout
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import read_json
from motioncomp.trajectories.checks import real_array

Episode = tuple[np.ndarray, np.ndarray]
DEFAULT_STATE_KEY = {"lerobot": layout.STATE, "npz": "q", "csv": None}


def _missing_key(key: str, where: Path, keys) -> MotioncompError:
    return MotioncompError(f"{where} has no state key '{key}' (it has: {', '.join(sorted(keys))})")


def _parquet_files(root: Path) -> list[Path]:
    files = sorted((root / layout.DATA_DIR).glob("*/*.parquet"))
    if not files:
        raise MotioncompError(f"LeRobot dataset {root} has no parquet files under {layout.DATA_DIR}/")
    for f in files:
        if not f.is_file():
            raise MotioncompError(f"LeRobot dataset {root}: {f.relative_to(root)} is not a regular parquet file "
                                  f"({'a directory' if f.is_dir() else 'not a file'})")
    return files


def _lerobot_info(root: Path) -> dict:
    if not (root / layout.INFO_PATH).exists():
        raise MotioncompError(f"{root} is not a LeRobot dataset (no {layout.INFO_PATH})")
    info = read_json(root / layout.INFO_PATH)  # an unreadable or invalid info.json is said to be so
    if not isinstance(info, dict):
        raise MotioncompError(f"{root}: {layout.INFO_PATH} must be a JSON object, got {type(info).__name__}")
    if not str(info.get("codebase_version")).startswith("v3."):
        raise MotioncompError(f"{root}: LeRobot codebase {info.get('codebase_version')} is not supported (v3.x only)")
    return info


def read_lerobot_episodes(root: Path, state_key: str) -> tuple[list[Episode], dict]:
    """The episodes of the LeRobot dataset at ``root`` from its ``state_key`` column, every column checked as
    :mod:`motioncomp.export.lerobot_columns` checks them for ``plot`` and ``evaluate``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from motioncomp.export.lerobot_columns import index_column, scalar_column, state_shape, vector_column

    info = _lerobot_info(root)
    if not isinstance(info.get("features"), dict) or state_key not in info["features"]:
        raise _missing_key(state_key, root, info.get("features") or {})
    state_shape(info, state_key, root)  # a feature entry that is not a JSON object: said so
    try:
        table = pa.concat_tables([pq.read_table(f) for f in _parquet_files(root)], promote_options="default")
    except (pa.ArrowException, OSError) as e:
        raise MotioncompError(f"corrupt LeRobot dataset {root}: {str(e).splitlines()[0]}") from None
    if state_key not in table.column_names:
        raise _missing_key(state_key, root, table.column_names)
    state = vector_column(table, state_key, None, root)
    episode, frame = index_column(table, "episode_index", root), index_column(table, "frame_index", root)
    fps = info.get("fps")
    if "timestamp" in table.column_names:
        t = scalar_column(table, "timestamp", root)
    elif isinstance(fps, (int, float)) and not isinstance(fps, bool) and fps > 0:
        t = frame / float(fps)
    else:
        raise MotioncompError(f"{root}: no timestamp column and no numeric fps in {layout.INFO_PATH}")
    episodes = []
    for e in np.unique(episode):
        rows = np.flatnonzero(episode == e)
        rows = rows[np.argsort(frame[rows], kind="stable")]
        episodes.append((t[rows], state[rows]))
    return episodes, {"format": "lerobot", "state_key": state_key, "robot_type": info.get("robot_type"), "fps": fps}


def npz_arrays(path: Path) -> dict[str, np.ndarray]:
    """The arrays of the .npz at ``path``; one-line errors for anything that is not a zip of plain arrays."""
    if not path.is_file():
        raise MotioncompError(f"{path} is not an .npz file ({'a directory' if path.is_dir() else 'not a regular file'})")
    with open(path, "rb") as f:
        head = f.read(4)
    if head[:4] != b"PK\x03\x04":
        kind = ("a .npy array" if head.startswith(b"\x93NUM") else "a zip archive" if head.startswith(b"PK") else
                "text (a CSV? pass --format csv)" if head and all(32 <= c < 127 or c in (9, 10, 13) for c in head)
                else "something else")
        raise MotioncompError(f"{path} is not an .npz archive: it looks like {kind}")
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: np.asarray(z[k]) for k in z.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as e:
        reason = "an array holds pickled objects" if "pickle" in str(e) else str(e).splitlines()[0] if str(e) else type(e).__name__
        raise MotioncompError(f"cannot read {path} as an .npz archive: {reason}") from None


def real_values(a: np.ndarray, what: str) -> np.ndarray:
    """``a`` as float64 when it holds real numbers; one-line error for strings, complex or structured arrays."""
    if a.dtype.kind == "V":
        raise MotioncompError(f"{what} must hold real numbers, not a structured dtype ({a.dtype})")
    return real_array(a, what)


def npz_times(path: Path, arrays: dict, shape: tuple[int, int]) -> np.ndarray:
    """(N, K) times of an .npz: its ``t``, else ``dt`` (an array or this package's ``meta`` JSON), else indices."""
    if "t" in arrays:
        t = real_values(arrays["t"], f"{path}: 't'")
        if t.shape not in (shape, shape[1:]):
            raise MotioncompError(f"{path}: 't' has shape {t.shape}; expected ({shape[1]},) or {shape}")
        return np.broadcast_to(t, shape)
    dt = arrays.get("dt")
    if dt is None and "meta" in arrays:  # a motioncomp trajectory file (generate, sample, compose) records its dt
        try:
            dt = json.loads(str(arrays["meta"])).get("dt")
        except (json.JSONDecodeError, AttributeError):
            raise MotioncompError(f"{path}: 'meta' is not a JSON object") from None
    if dt is None:
        return np.broadcast_to(np.arange(shape[1], dtype=np.float64), shape)
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.ndarray)):
        raise MotioncompError(f"{path}: 'dt' must be one positive number of seconds, got {dt!r}")
    dt = real_values(np.asarray(dt), f"{path}: 'dt'")
    if dt.shape != () or not (np.isfinite(dt) and dt > 0):
        raise MotioncompError(f"{path}: 'dt' must be one positive number of seconds, got {np.asarray(dt).tolist()!r}")
    return np.broadcast_to(np.arange(shape[1]) * float(dt), shape)


def read_npz_episodes(path: Path, state_key: str) -> tuple[list[Episode], dict]:
    """The episodes of an .npz of joint trajectories (see the module docstring)."""
    arrays = npz_arrays(path)
    if state_key not in arrays:
        raise _missing_key(state_key, path, arrays)
    q = real_values(arrays[state_key], f"{path}: '{state_key}'")
    q = q[None] if q.ndim == 2 else q
    if q.ndim != 3:
        raise MotioncompError(f"{path}: '{state_key}' must have shape (N, K, dof) or (K, dof), got {q.shape}")
    t = npz_times(path, arrays, q.shape[:2])
    return [(t[i], q[i]) for i in range(len(q))], {"format": "npz", "state_key": state_key}


def read_episodes(source: Path, fmt: str, state_key: str | None = None,
                  **table_options) -> tuple[list[Episode], dict]:
    """The episodes of ``source`` in format ``fmt`` (lerobot, csv, npz), with ``state_key`` or the format's default;
    ``table_options`` (columns, units) go to :func:`motioncomp.export.recording.csv_episodes`."""
    source = Path(source)
    if not source.exists():
        raise MotioncompError(f"not found: {source}")
    if fmt == "csv":
        if state_key is not None:
            raise MotioncompError("--state-key does not apply to CSV (use --joint-columns)")
        from motioncomp.export.recording import csv_episodes

        return csv_episodes(source, **table_options)
    given = sorted(k for k, v in table_options.items() if v not in (None, "rad"))
    if given:
        raise MotioncompError(f"--{given[0].replace('_', '-')} applies to CSV recordings only")
    key = state_key or DEFAULT_STATE_KEY[fmt]
    return read_lerobot_episodes(source, key) if fmt == "lerobot" else read_npz_episodes(source, key)


def detect_format(source: Path) -> str:
    """lerobot for a directory with ``meta/info.json``, csv for a directory of CSV files, csv or npz by suffix."""
    source = Path(source)
    if source.is_dir():
        if (source / layout.INFO_PATH).exists():
            return "lerobot"
        if any(p.name.endswith((".csv", ".csv.gz")) for p in source.iterdir()):
            return "csv"
        raise MotioncompError(f"{source} is a directory but not a LeRobot dataset (no {layout.INFO_PATH}) and holds "
                              "no .csv recordings; pass --format")
    name = source.name.lower()
    if name.endswith((".csv", ".csv.gz", ".tsv", ".txt")):
        return "csv"
    if name.endswith(".npz"):
        return "npz"
    raise MotioncompError(f"cannot tell the format of {source}: pass --format lerobot, csv or npz")
