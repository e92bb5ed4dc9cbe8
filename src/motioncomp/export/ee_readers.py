"""Task-space recordings (``import --ee``): end-effector positions, and optionally orientations, over time.

From a CSV (the same sniffing as joint recordings: :mod:`motioncomp.export.table_text`) the position
columns are ``x, y, z`` (also ``ee_x``, ``pos_x``, ``position_x``, ``px`` and the like) and the
optional orientation a unit quaternion ``qw, qx, qy, qz`` (also ``quat_w`` ...), or ``--ee-columns``
names 3 or 7 columns in that order; from an .npz, ``ee`` (N, K, 3) or (K, 3) (``--state-key``) and
optionally ``quat`` (N, K, 4, w first), timed as joint .npz files are. Positions are metres in the
FR3's base frame. Each episode is ``(t (K,), positions (K, 3), quaternions (K, 4) or None)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motioncomp.export.demo_readers import npz_arrays, npz_times, real_values
from motioncomp.export.recording import SECONDS, detect_time_unit
from motioncomp.export.table_columns import numbers, time_and_episode
from motioncomp.export.table_text import Table, read_table
from motioncomp.runtime.errors import MotioncompError

EEEpisode = tuple[np.ndarray, np.ndarray, "np.ndarray | None"]
POSITION_NAMES = (("x", "y", "z"), ("ee_x", "ee_y", "ee_z"), ("pos_x", "pos_y", "pos_z"),
                  ("position_x", "position_y", "position_z"), ("px", "py", "pz"), ("ee.x", "ee.y", "ee.z"))
QUATERNION_NAMES = (("qw", "qx", "qy", "qz"), ("quat_w", "quat_x", "quat_y", "quat_z"),
                    ("orientation_w", "orientation_x", "orientation_y", "orientation_z"))


def _find(table: Table, families: tuple[tuple[str, ...], ...]) -> list[str] | None:
    lower = {h.lower(): h for h in table.header}
    for names in families:
        if all(n in lower for n in names):
            return [lower[n] for n in names]
    return None


def ee_columns(table: Table, given: str | None) -> tuple[list[str], list[str] | None]:
    """The position columns and the quaternion columns (w, x, y, z; None without orientations) of ``table``."""
    if given is not None:
        names = [n.strip() for n in given.split(",") if n.strip()]
        missing = [n for n in names if n not in table.header]
        if len(names) not in (3, 7) or missing:
            raise MotioncompError(f"{table.path}: --ee-columns needs 3 position columns and optionally 4 quaternion "
                                  f"columns (w, x, y, z) of the file; got {given!r}" +
                                  (f" (no column {', '.join(map(repr, missing))})" if missing else ""))
        return names[:3], names[3:] or None
    position = _find(table, POSITION_NAMES)
    if position is None:
        raise MotioncompError(f"{table.path}: no end-effector position columns (looked for x,y,z, ee_x.., pos_x.., "
                              f"position_x..; it has: {', '.join(table.header)}); pass --ee-columns")
    return position, _find(table, QUATERNION_NAMES)


def csv_ee_episodes(path: Path, time_column: str | None, ee_cols: str | None,
                    episode_column: str | None, time_unit: str | None) -> tuple[list[EEEpisode], dict]:
    """The end-effector episodes of a CSV (one recording without an episode column)."""
    table = read_table(path)
    time, episode = time_and_episode(table, time_column, episode_column)
    position, quat = ee_columns(table, ee_cols)
    t, p = numbers(table, [time])[:, 0], numbers(table, position)
    w = numbers(table, quat) if quat else None
    unit, why = (time_unit, "given") if time_unit else detect_time_unit(time, t)
    ids = numbers(table, [episode])[:, 0] if episode else np.zeros(len(t))
    if not np.isfinite(ids).all():
        raise MotioncompError(f"{path}: an episode id in column '{episode}' is not a finite number")
    out = []
    for e in dict.fromkeys(ids.tolist()):
        rows = ids == e
        out.append(((t[rows] - t[rows][0]) * SECONDS[unit], p[rows], None if w is None else w[rows]))
    return out, {"format": "csv", "time_column": time, "ee_columns": position + (quat or []), "time_unit": unit,
                 "time_unit_from": why, "delimiter": table.delimiter}


def npz_ee_episodes(path: Path, key: str | None) -> tuple[list[EEEpisode], dict]:
    """The end-effector episodes of an .npz (``key``, default ``ee``; optional ``quat``)."""
    arrays, key = npz_arrays(path), key or "ee"
    if key not in arrays:
        raise MotioncompError(f"{path} has no end-effector key '{key}' (it has: {', '.join(sorted(arrays))})")
    p = real_values(arrays[key], f"{path}: '{key}'")
    p = p[None] if p.ndim == 2 else p
    if p.ndim != 3 or p.shape[-1] != 3:
        raise MotioncompError(f"{path}: '{key}' must have shape (N, K, 3) or (K, 3), got {p.shape}")
    w = None
    if "quat" in arrays:
        w = real_values(arrays["quat"], f"{path}: 'quat'")
        w = w[None] if w.ndim == 2 else w
        if w.shape != p.shape[:2] + (4,):
            raise MotioncompError(f"{path}: 'quat' has shape {w.shape}, expected {p.shape[:2] + (4,)} (w, x, y, z)")
    t = npz_times(path, arrays, p.shape[:2])
    return ([(t[i] - t[i][0], p[i], None if w is None else w[i]) for i in range(len(p))],
            {"format": "npz", "state_key": key})


def read_ee_episodes(source: Path, fmt: str, state_key: str | None, table_options: dict,
                     ee_cols: str | None) -> tuple[list[EEEpisode], dict]:
    """The end-effector episodes of ``source`` (csv or npz)."""
    if fmt == "csv":
        if table_options.get("joint_columns") or table_options.get("units") != "rad":
            raise MotioncompError("--joint-columns and --units do not apply to --ee recordings (positions in metres)")
        return csv_ee_episodes(Path(source), table_options.get("time_column"), ee_cols,
                               table_options.get("episode_column"), table_options.get("time_unit"))
    if fmt == "npz":
        given = sorted(k for k, v in table_options.items() if v not in (None, "rad"))
        if given:
            raise MotioncompError(f"--{given[0].replace('_', '-')} applies to CSV recordings only")
        return npz_ee_episodes(Path(source), state_key)
    raise MotioncompError(f"--ee reads CSV or .npz end-effector recordings, not {fmt}")
