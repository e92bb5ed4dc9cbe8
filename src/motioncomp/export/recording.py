"""Recorded tables as episodes: time units (s, ms, us, ns: from the column name or the spacing), angle units
(rad or deg, with angles above 2π caught), and one episode per episode id, or the whole file as one.

:func:`table_episodes` turns a :class:`~motioncomp.export.table_text.Table` into ``(t, q)`` episodes in
seconds and radians, each ``t`` starting where the recording does; :func:`csv_episodes` reads a file
or a directory of files (one episode per file, in name order) that way.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np

from motioncomp.export.table_columns import choose_columns, numbers
from motioncomp.export.table_text import Table, read_table
from motioncomp.runtime.errors import MotioncompError

TimeUnit = Literal["s", "ms", "us", "ns"]
AngleUnit = Literal["rad", "deg"]
SECONDS: dict[str, float] = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
Episode = tuple[np.ndarray, np.ndarray]


def detect_time_unit(name: str, t: np.ndarray) -> tuple[str, str]:
    """The unit of the times ``t`` in column ``name`` and why: a ``_ms``/``_ns``/``_us``/``_s`` suffix of the
    name, else the median spacing (>= 1e4: ns; >= 0.5: ms, i.e. up to 2 kHz; below: s, down to 2 Hz)."""
    for unit in ("ms", "us", "ns", "s"):
        if name.lower().endswith(f"_{unit}") or name.lower().endswith(f"[{unit}]"):
            return unit, f"from the column name '{name}'"
    steps = np.diff(t)
    steps = steps[np.isfinite(steps) & (steps > 0)]
    if not len(steps):
        return "s", "assumed"
    spacing = float(np.median(steps))
    unit = "ns" if spacing >= 1e4 else "ms" if spacing >= 0.5 else "s"
    return unit, f"median spacing {spacing:g}"


def check_radians(q: np.ndarray, joints: list[str], where: str, hint: str = "pass --units deg") -> None:
    """One-line error when a joint angle given as radians exceeds 2π in magnitude: degrees, most likely."""
    finite = np.where(np.isfinite(q), np.abs(q), 0.0)
    if finite.size and finite.max() > 2 * np.pi:
        r, j = np.unravel_index(int(np.argmax(finite)), finite.shape)
        raise MotioncompError(f"{where}: joint {joints[j]} reaches {q[r, j]:g}, beyond 2π rad: the angles look "
                              f"like degrees; {hint}")


def _episode_ids(table: Table, column: str) -> tuple[np.ndarray, list[float]]:
    ids = numbers(table, [column])[:, 0]
    if not np.isfinite(ids).all():
        r = int(np.flatnonzero(~np.isfinite(ids))[0])
        raise MotioncompError(f"{table.path}: line {table.lines[r]}: episode id '{table.rows[r][table.header.index(column)]}' "
                              f"in column '{column}' is not a finite number")
    return ids, list(dict.fromkeys(ids.tolist()))  # episodes in order of first appearance; rows in file order


def table_episodes(table: Table, *, time_column: str | None = None, joint_columns: str | None = None,
                   episode_column: str | None = None, time_unit: TimeUnit | None = None,
                   units: AngleUnit = "rad") -> tuple[list[Episode], dict]:
    """The episodes of ``table`` in seconds and radians, and what was chosen (columns, units, delimiter)."""
    cols = choose_columns(table, time_column, joint_columns, episode_column)
    t = numbers(table, [cols.time])[:, 0]
    q = numbers(table, cols.joints)
    unit, why = (time_unit, "given") if time_unit else detect_time_unit(cols.time, t)
    if units == "deg":
        q = np.deg2rad(q)
    else:
        check_radians(q, [f"'{c}'" for c in cols.joints], str(table.path))
    if cols.episode is None:
        split = [(t, q)]
    else:
        ids, order = _episode_ids(table, cols.episode)
        split = [(t[ids == e], q[ids == e]) for e in order]
    # times relative to each episode's start: absolute (epoch) nanoseconds keep their spacing exactly
    episodes = [((te - te[0]) * SECONDS[unit], qe) for te, qe in split]
    described = {"format": "csv", "delimiter": table.delimiter, "time_column": cols.time,
                 "episode_column": cols.episode, "joint_columns": cols.joints, "time_unit": unit,
                 "time_unit_from": why, "units": units}
    return episodes, described


def csv_episodes(source: Path, **options) -> tuple[list[Episode], dict]:
    """:func:`table_episodes` of a CSV file, or of every ``*.csv``/``*.csv.gz`` in a directory (one file, one
    recording: episodes in file-name order; the files must share their columns)."""
    source = Path(source)
    if not source.is_dir():
        return table_episodes(read_table(source), **options)
    files = sorted(p for p in source.iterdir() if p.name.endswith((".csv", ".csv.gz")))
    if not files:
        raise MotioncompError(f"{source} holds no .csv files")
    episodes, described = [], None
    for path in files:
        found, info = table_episodes(read_table(path), **options)
        if described is not None and info["joint_columns"] != described["joint_columns"]:
            raise MotioncompError(f"{path}: joint columns {', '.join(info['joint_columns'])} differ from "
                                  f"{files[0].name}'s ({', '.join(described['joint_columns'])})")
        described = described or info
        episodes += found
    return episodes, {**described, "files": [p.name for p in files]}
