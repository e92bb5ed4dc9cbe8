"""Atomic file writes and the trajectory-set format shared by datasets, samples and compositions.

A trajectory set is either a dataset directory (``episodes.npz`` + ``meta.json``) or a single
``.npz`` file. Both hold ``q`` (N, L+1, 7) joint positions with q0 first and ``ee`` (N, L+1, 3)
end-effector positions; ``label`` (N,) and ``params`` are optional. A single ``.npz`` file keeps
its metadata as a JSON string under the key ``meta``. End-effector paths of joint trajectories
come from :func:`end_effector_paths`, the one forward-kinematics call site for trajectory sets.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from motioncomp.errors import MotioncompError

EPISODES_FILE = "episodes.npz"
META_FILE = "meta.json"


def _atomic_write(path: Path, write: Callable[[Any], None], mode: str = "wb") -> None:
    """Write via ``write(fileobj)`` into a temp file beside ``path``, then rename over it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file, then rename)."""
    _atomic_write(path, lambda f: f.write(data))


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    _atomic_write(path, lambda f: f.write(text), mode="w")


def atomic_write_json(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False, default=_json_default) + "\n")


def atomic_save_npz(path: Path, **arrays: np.ndarray) -> None:
    """Save arrays to an uncompressed ``.npz`` at ``path`` atomically."""
    _atomic_write(path, lambda f: np.savez(f, **arrays))


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def read_json(path: Path) -> dict:
    """Read a JSON object, raising a one-line :class:`MotioncompError` if missing or corrupt."""
    path = Path(path)
    if not path.is_file():
        raise MotioncompError(f"file not found: {path}")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise MotioncompError(f"corrupt JSON file {path}: {e}") from None


def end_effector_paths(q: np.ndarray) -> np.ndarray:
    """End-effector positions (..., 3) float64 of joint configurations q (..., dof), by the robot's forward kinematics."""
    from motioncomp.robot.kinematics import default_fk  # lazy: loads the robot model

    return np.asarray(default_fk().ee(q), dtype=np.float64)


@dataclass
class TrajectorySet:
    """Joint trajectories with their end-effector paths, labels and free-form metadata."""

    q: np.ndarray  # (N, L+1, dof), q0 first
    ee: np.ndarray | None = None  # (N, L+1, 3)
    label: np.ndarray | None = None  # (N,)
    params: np.ndarray | None = None  # (N, P), primitive parameters, NaN where unused
    meta: dict = field(default_factory=dict)

    @classmethod
    def from_joints(cls, q: np.ndarray, label: np.ndarray | None = None, params: np.ndarray | None = None,
                    meta: dict | None = None) -> "TrajectorySet":
        """A set of joint trajectories q (N, L+1, dof) with ``ee`` computed by :func:`end_effector_paths`."""
        return cls(q=q, ee=end_effector_paths(q), label=label, params=params, meta=dict(meta or {}))

    def ee_paths(self) -> np.ndarray:
        """End-effector paths (N, L+1, 3): the stored ``ee``, else computed from ``q`` once and stored."""
        if self.ee is None:
            self.ee = end_effector_paths(self.q)
        return self.ee

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def horizon(self) -> int:
        """Number of steps L after the initial state."""
        return int(self.q.shape[1]) - 1

    @property
    def q0(self) -> np.ndarray:
        """Initial joint states, (N, dof)."""
        return self.q[:, 0]

    def subset(self, index: np.ndarray) -> "TrajectorySet":
        """The trajectories at ``index`` (indices or a boolean mask), sharing the metadata."""
        pick = lambda a: None if a is None else a[index]  # noqa: E731
        return TrajectorySet(self.q[index], pick(self.ee), pick(self.label), pick(self.params), dict(self.meta))


def load_q0_array(path: Path, what: str, dof: int) -> np.ndarray:
    """Initial states (n, dof) float64 from a ``.npy`` array of shape (n, dof) or (dof,); ``what`` names the file
    in the one-line errors (missing, corrupt, wrong shape)."""
    path = Path(path)
    if not path.is_file():
        raise MotioncompError(f"{what} not found: {path}")
    try:
        q0 = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as e:
        raise MotioncompError(f"corrupt {what} {path}: {e}") from None
    q0 = np.asarray(q0, dtype=np.float64)
    if q0.ndim == 1:
        q0 = q0[None]
    if q0.ndim != 2 or q0.shape[1] != dof or q0.shape[0] == 0:
        raise MotioncompError(f"{what} {path} must hold q0 of shape (m, {dof}) or ({dof},), got {q0.shape}")
    return q0


def save_trajectories(path: Path, traj: TrajectorySet) -> None:
    """Save a trajectory set as one ``.npz`` (metadata embedded), or as a dataset dir if ``path`` has no suffix."""
    path = Path(path)
    arrays = {"q": traj.q}
    for name in ("ee", "label", "params"):
        if getattr(traj, name) is not None:
            arrays[name] = getattr(traj, name)
    if path.suffix == ".npz":
        arrays["meta"] = np.array(json.dumps(traj.meta, default=_json_default))
        atomic_save_npz(path, **arrays)
    else:
        atomic_save_npz(path / EPISODES_FILE, **arrays)
        atomic_write_json(path / META_FILE, traj.meta)


def load_trajectories(path: Path) -> TrajectorySet:
    """Load a dataset directory, a trajectory ``.npz`` or a LeRobot export; one-line errors for missing/corrupt input."""
    path = Path(path)
    from motioncomp.export import read_export  # lazy: the exporter builds on this module

    if (exported := read_export(path)) is not None:
        return exported
    if path.is_dir():
        npz_path, meta = path / EPISODES_FILE, None
        if (path / META_FILE).exists():
            meta = read_json(path / META_FILE)
    else:
        npz_path, meta = path, None
    if not npz_path.is_file():
        raise MotioncompError(f"no trajectory set at {path} (expected a dataset dir with {EPISODES_FILE} or a .npz file)")
    try:
        with np.load(npz_path, allow_pickle=False) as z:
            files = set(z.files)
            if "q" not in files:
                raise MotioncompError(f"{npz_path} has no 'q' array (keys: {sorted(files)})")
            q = np.asarray(z["q"], dtype=np.float64)
            ee = np.asarray(z["ee"], dtype=np.float64) if "ee" in files else None
            label = np.asarray(z["label"]) if "label" in files else None
            params = np.asarray(z["params"]) if "params" in files else None
            if meta is None and "meta" in files:
                meta = json.loads(str(z["meta"]))
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, json.JSONDecodeError) as e:
        # numpy's own text for a non-npz file suggests unpickling it: never do that with an unknown file.
        reason = "not a valid .npz archive" if "pickle" in str(e) else str(e)
        raise MotioncompError(f"corrupt trajectory file {npz_path}: {reason}") from None
    if q.ndim != 3:
        raise MotioncompError(f"{npz_path}: 'q' must have shape (N, L+1, dof), got {q.shape}")
    if ee is not None and ee.shape != q.shape[:2] + (3,):
        raise MotioncompError(f"{npz_path}: 'ee' has shape {ee.shape}, expected {q.shape[:2] + (3,)}")
    if not np.isfinite(q).all():
        raise MotioncompError(f"{npz_path}: 'q' contains NaN or inf")
    return TrajectorySet(q=q, ee=ee, label=label, params=params, meta=meta or {})
