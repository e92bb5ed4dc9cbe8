"""Which columns of a recorded table are the time, the episode and the 7 joint positions, and their numbers.

Defaults find what loggers write: a time column named ``t``, ``time``, ``timestamp``, ``stamp`` or
``time_s``/``time_ms``/``time_ns`` (any case); an optional episode column (``episode``,
``episode_index``, ``trajectory``: our own stream CSV); and the joints as ``joint_1..7``,
``joint1..7``, ``q1..q7``, ``q_1..q_7``, ``panda_joint1..7``, ``fr3_joint1..7``, ``j1..j7`` or
``position_0..6``, ordered by their number. ``--joint-columns`` takes a regular expression
(``'joint_[1-7]'``, matched against whole names, ordered by the number in them) or a comma-separated
list of names (in that order). A file whose columns match none of these but that has exactly 7
others keeps them, in file order. Duplicated names, text in a numeric column, and ambiguous
selections are one-line errors naming the column and the line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from motioncomp.export.table_text import Table
from motioncomp.robot.fr3 import DOF
from motioncomp.runtime.errors import MotioncompError

TIME_NAMES = ("t", "time", "timestamp", "stamp", "time_s", "t_s", "time_ms", "t_ms", "time_ns", "t_ns",
              "timestamp_ns", "timestamp_ms", "time_us", "timestamp_us")
EPISODE_NAMES = ("episode", "episode_index", "episode_id", "trajectory")
JOINT_PATTERNS = (r"joint[ _]?([1-7])", r"q_?([1-7])", r"panda_joint([1-7])", r"fr3_joint([1-7])", r"j([1-7])",
                  r"position_([0-6])", r"joint[ _]?([0-6])", r"q_?([0-6])")


@dataclass(frozen=True)
class Columns:
    """The chosen column names: time, episode (or None: the file is one recording) and the joints in order."""

    time: str
    episode: str | None
    joints: list[str]


def _unique(table: Table, names: list[str]) -> None:
    for name in names:
        where = [i + 1 for i, h in enumerate(table.header) if h == name]
        if len(where) > 1:
            raise MotioncompError(f"{table.path}: column '{name}' appears {len(where)} times (columns "
                                  f"{', '.join(map(str, where))}); rename one")


def _by_pattern(header: list[str], pattern: str) -> list[str]:
    """The names matching ``pattern`` (whole name, any case), ordered by the first number in them."""
    try:
        rx = re.compile(pattern, re.IGNORECASE)
    except re.error as e:
        raise MotioncompError(f"--joint-columns '{pattern}' is not a valid regular expression ({e})") from None
    found = [h for h in header if rx.fullmatch(h)]
    number = lambda h: int(m[1]) if (m := re.search(r"(\d+)", h)) else 0  # noqa: E731
    return sorted(found, key=number)


def _default_joints(table: Table, taken: set[str]) -> list[str]:
    for pattern in JOINT_PATTERNS:
        found = _by_pattern(table.header, pattern)
        if len(found) == DOF and len({re.fullmatch(pattern, h, re.I)[1] for h in found}) == DOF:
            return found
    rest = [h for h in table.header if h not in taken]
    if len(rest) == DOF:
        return rest
    raise MotioncompError(f"{table.path}: cannot tell which columns are the {DOF} joint positions (looked for "
                          f"joint_1..7, q1..q7, panda_joint1..7, position_0..6; it has: {', '.join(table.header)}); "
                          "pass --joint-columns")


def time_and_episode(table: Table, time: str | None = None, episode: str | None = None) -> tuple[str, str | None]:
    """The time column and the episode column (None: the file is one recording) of ``table``: given or found."""
    header = table.header
    lower = {h.lower(): h for h in reversed(header)}
    for flag, name in (("--time-column", time), ("--episode-column", episode)):
        if name is not None and name not in header:
            raise MotioncompError(f"{table.path}: no column '{name}' ({flag}); it has: {', '.join(header)}")
    time = time or next((lower[n] for n in TIME_NAMES if n in lower), None)
    if time is None:
        raise MotioncompError(f"{table.path}: no time column (looked for {', '.join(TIME_NAMES[:4])}; it has: "
                              f"{', '.join(header)}); pass --time-column")
    return time, episode or next((lower[n] for n in EPISODE_NAMES if n in lower), None)


def choose_columns(table: Table, time: str | None = None, joints: str | None = None,
                   episode: str | None = None) -> Columns:
    """The time, episode and joint columns of ``table``: the given names or pattern, else the defaults."""
    header = table.header
    time, episode = time_and_episode(table, time, episode)
    taken = {time, episode} - {None}
    if joints is None:
        chosen = _default_joints(table, taken)
    elif "," in joints:
        chosen = [j.strip() for j in joints.split(",") if j.strip()]
        missing = [j for j in chosen if j not in header]
        if missing:
            raise MotioncompError(f"{table.path}: no column {', '.join(map(repr, missing))} (--joint-columns); "
                                  f"it has: {', '.join(header)}")
    else:
        chosen = _by_pattern(header, joints)
    if len(chosen) != DOF:
        raise MotioncompError(f"{table.path}: --joint-columns '{joints}' selects {len(chosen)} columns "
                              f"({', '.join(chosen) or 'none'}); the FR3 has {DOF} joints")
    _unique(table, [time, *([episode] if episode else []), *chosen])
    if taken & set(chosen) or len(set(chosen)) != DOF:
        raise MotioncompError(f"{table.path}: the joint columns {', '.join(chosen)} repeat a column or overlap "
                              f"the time/episode column")
    return Columns(time, episode, chosen)


def numbers(table: Table, names: list[str]) -> np.ndarray:
    """The columns ``names`` of ``table`` as float64 (rows, len(names)); text is a one-line error naming it."""
    index = [table.header.index(n) for n in names]
    try:  # fast: numpy parses the strings; the loop below finds the cell it could not
        return np.array([[row[i] for i in index] for row in table.rows], dtype=str).astype(np.float64)
    except ValueError:
        pass
    out = np.empty((len(table.rows), len(index)))
    for r, row in enumerate(table.rows):
        for c, i in enumerate(index):
            try:
                out[r, c] = float(row[i])
            except ValueError:
                raise MotioncompError(f"{table.path}: line {table.lines[r]}, column '{names[c]}': "
                                      f"'{row[i][:40]}' is not a number") from None
    return out
