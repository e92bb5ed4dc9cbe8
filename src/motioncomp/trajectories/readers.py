"""Readers of trajectory sets stored in other tools' formats, registered by the packages that write them.

The trajectory-set format sits below the exporters, so it never imports them: an exporter
declares its reader as an entry point in the group :data:`ENTRY_POINT_GROUP` (the package's own
``lerobot`` reader does, in ``pyproject.toml``), or registers one at run time with
:func:`register_reader`. :func:`motioncomp.trajectories.load_trajectories` asks every registered
reader, in registration order, before it reads the native format.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:
    from motioncomp.trajectories.trajectory_set import TrajectorySet

ENTRY_POINT_GROUP = "motioncomp.trajectory_readers"


@dataclass(frozen=True)
class TrajectoryReader:
    """A foreign format: ``detect(path)`` says cheaply whether ``path`` holds one, ``read(path)`` loads it."""

    name: str
    detect: Callable[[Path], bool]
    read: Callable[[Path], "TrajectorySet"]


_READERS: dict[str, TrajectoryReader] = {}
_entry_points_loaded = False


def register_reader(reader: TrajectoryReader) -> None:
    """Add ``reader`` to the registry (a reader of the same name is replaced)."""
    _READERS[reader.name] = reader


def registered_readers() -> tuple[TrajectoryReader, ...]:
    """Every registered reader; the entry points are loaded on the first call."""
    global _entry_points_loaded
    if not _entry_points_loaded:
        _entry_points_loaded = True
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            _READERS.setdefault(ep.name, ep.load())
    return tuple(_READERS.values())


def read_registered(path: Path) -> "TrajectorySet | None":
    """The trajectory set at ``path`` read by the first reader that recognises it, or None if none does."""
    path = Path(path)
    for reader in registered_readers():
        if reader.detect(path):
            return reader.read(path)
    return None
