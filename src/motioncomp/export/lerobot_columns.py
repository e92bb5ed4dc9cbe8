"""Typed reads of a LeRobot dataset's columns and info.json: every value checked before it becomes an array.

A foreign file can hold anything parquet allows: strings where numbers belong, null rows, lists of
the wrong width. Each reader here returns numbers of the documented type and shape, or raises a
one-line :class:`MotioncompError` naming the dataset, the column and the first offending row;
nothing is coerced, padded or realigned.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from motioncomp.runtime.errors import MotioncompError


def _is_list(t: pa.DataType) -> bool:
    return pa.types.is_list(t) or pa.types.is_large_list(t) or pa.types.is_fixed_size_list(t)


def _is_number(t: pa.DataType) -> bool:
    return pa.types.is_floating(t) or pa.types.is_integer(t)


def vector_column(table: pa.Table, name: str, width: int | None, root: Path) -> np.ndarray:
    """Column ``name`` as float64 (rows, width): every row a list of exactly ``width`` numbers (None: the
    first row's count), none null."""
    col = table.column(name).combine_chunks()
    if not _is_list(col.type) or not _is_number(col.type.value_type):
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' must hold lists of {width or 'equal numbers of'} "
                              f"numbers, got {col.type}")
    if col.null_count:
        row = int(np.flatnonzero(col.is_null().to_numpy(zero_copy_only=False))[0])
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' row {row} is null")
    lengths = pc.list_value_length(col).to_numpy(zero_copy_only=False)
    if width is None:
        width = int(lengths[0]) if len(lengths) else 0
    if width <= 0:
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' holds empty lists")
    if np.any(lengths != width):
        row = int(np.flatnonzero(lengths != width)[0])
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' row {row} has {lengths[row]} values, "
                              f"expected {width} (rows of different widths are not realigned)")
    values = col.flatten()
    if values.null_count:
        row = int(np.flatnonzero(values.is_null().to_numpy(zero_copy_only=False))[0]) // width
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' row {row} holds a null value")
    return np.asarray(values.to_numpy(zero_copy_only=False), dtype=np.float64).reshape(-1, width)


def index_column(table: pa.Table, name: str, root: Path) -> np.ndarray:
    """Column ``name`` as int64: integers, none null or negative."""
    if name not in table.column_names:
        raise MotioncompError(f"LeRobot dataset {root}: no '{name}' column")
    col = table.column(name).combine_chunks()
    if not pa.types.is_integer(col.type):
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' must hold integers, got {col.type}")
    if col.null_count:
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' has {col.null_count} null rows")
    values = col.to_numpy(zero_copy_only=False).astype(np.int64)
    if len(values) and values.min() < 0:
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' holds a negative index ({values.min()})")
    return values


def state_shape(info: dict, feature: str, root: Path) -> list:
    """The ``shape`` of ``info["features"][feature]``; one-line errors when either is not a JSON object."""
    features = info.get("features")
    if not isinstance(features, dict):
        raise MotioncompError(f"{root}: info.json 'features' must be a JSON object, got {type(features).__name__}")
    entry = features.get(feature)
    if not isinstance(entry, dict):
        raise MotioncompError(f"{root}: info.json feature '{feature}' must be a JSON object with a shape, "
                              f"got {type(entry).__name__}")
    shape = entry.get("shape")
    return list(shape) if isinstance(shape, list) else shape


def check_totals(info: dict, episodes: int, frames: int, root: Path) -> None:
    """One-line error when info.json's ``total_episodes``/``total_frames`` contradict the parquet files."""
    for key, actual in (("total_episodes", episodes), ("total_frames", frames)):
        stored = info.get(key)
        if stored is not None and (isinstance(stored, bool) or stored != actual):
            raise MotioncompError(f"{root}: info.json {key}={stored!r} contradicts the data ({actual})")


def scalar_column(table: pa.Table, name: str, root: Path) -> np.ndarray:
    """Column ``name`` as float64 (rows,): numbers, none null."""
    col = table.column(name).combine_chunks()
    if not _is_number(col.type):
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' must hold numbers, got {col.type}")
    if col.null_count:
        row = int(np.flatnonzero(col.is_null().to_numpy(zero_copy_only=False))[0])
        raise MotioncompError(f"LeRobot dataset {root}: '{name}' row {row} is null")
    return np.asarray(col.to_numpy(zero_copy_only=False), dtype=np.float64)
