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
from motioncomp.faults import fault_point
from motioncomp.io_validate import check_meta, check_set, joint_limit_excess, q0_array_error, real_array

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
        fault_point(f"atomic:{path.name}")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def remove_stale_temporaries(directory: Path, names: tuple[str, ...]) -> list[Path]:
    """Delete the temp files :func:`_atomic_write` leaves for ``names`` in ``directory`` when a process is killed."""
    removed = []
    for name in names:
        for tmp in Path(directory).glob(f".{name}.*.tmp"):
            tmp.unlink(missing_ok=True)
            removed.append(tmp)
    return removed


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
    except PermissionError:
        raise MotioncompError(f"cannot read {path}: permission denied") from None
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

    def outside_limits(self) -> tuple[int, float]:
        """(number of trajectories that leave the FR3's joint limits, largest excess in rad)."""
        return joint_limit_excess(self.q)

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
        raise q0_array_error(path, what, e) from None
    if not isinstance(q0, np.ndarray):  # an .npz archive under a .npy name
        q0.close()
        raise MotioncompError(f"{what} {path} is an .npz archive, not a .npy array")
    q0 = real_array(q0, f"{what} {path}")
    if q0.ndim == 1:
        q0 = q0[None]
    if q0.ndim != 2 or q0.shape[1] != dof or q0.shape[0] == 0:
        raise MotioncompError(f"{what} {path} must hold q0 of shape (m, {dof}) or ({dof},), got {q0.shape}")
    if not np.isfinite(q0).all():
        raise MotioncompError(f"{what} {path} contains NaN or inf")
    return q0


def save_trajectories(path: Path, traj: TrajectorySet) -> None:
    """Save a trajectory set as one ``.npz`` (metadata embedded), or as a dataset dir if ``path`` has no suffix.

    A dataset dir's ``episodes.npz`` embeds the metadata too, and is written before ``meta.json``
    (its readable copy): a kill between the two leaves arrays whose own metadata disagrees with the
    stale ``meta.json``, which :func:`load_trajectories` rejects, or (in a fresh dir) a whole set.
    """
    path = Path(path)
    arrays = {"q": traj.q}
    for name in ("ee", "label", "params"):
        if getattr(traj, name) is not None:
            arrays[name] = getattr(traj, name)
    arrays["meta"] = np.array(json.dumps(traj.meta, default=_json_default))
    if path.suffix == ".npz":
        atomic_save_npz(path, **arrays)
        return
    path.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path, (EPISODES_FILE, META_FILE))
    atomic_save_npz(path / EPISODES_FILE, **arrays)
    fault_point("dataset:between-writes")
    atomic_write_json(path / META_FILE, traj.meta)


def _read_npz(npz_path: Path) -> dict:
    """The arrays of a trajectory ``.npz`` (``meta`` parsed); one-line errors for unreadable or corrupt files."""
    try:
        with np.load(npz_path, allow_pickle=False) as z:
            files = set(z.files)
            if "q" not in files:
                raise MotioncompError(f"{npz_path} has no 'q' array (keys: {sorted(files)})")
            out = {k: np.asarray(z[k]) for k in ("q", "ee", "label", "params") if k in files}
            if "meta" in files:
                out["meta"] = json.loads(str(z["meta"]))
            return out
    except PermissionError:
        raise MotioncompError(f"cannot read trajectory file {npz_path}: permission denied") from None
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, json.JSONDecodeError, KeyError) as e:
        # numpy's own text for a non-npz file suggests unpickling it: never do that with an unknown file.
        reason = "not a valid .npz archive" if "pickle" in str(e) else str(e).splitlines()[0] if str(e) else type(e).__name__
        raise MotioncompError(f"corrupt trajectory file {npz_path}: {reason}") from None


def load_trajectories(path: Path) -> TrajectorySet:
    """Load a dataset directory, a trajectory ``.npz`` or a LeRobot export, validated (:mod:`motioncomp.io_validate`);
    one-line errors."""
    path = Path(path)
    from motioncomp.export import read_export  # lazy: the exporter builds on this module

    if (exported := read_export(path)) is not None:
        return exported
    npz_path = path / EPISODES_FILE if path.is_dir() else path
    if not npz_path.is_file():
        raise MotioncompError(f"no trajectory set at {path} (expected a dataset dir with {EPISODES_FILE} or a .npz file)")
    z = _read_npz(npz_path)
    meta = check_meta(z.get("meta"), npz_path) if "meta" in z else None
    if path.is_dir() and (path / META_FILE).exists():
        stored = check_meta(read_json(path / META_FILE), path / META_FILE)
        if meta is not None and stored != meta:
            raise MotioncompError(f"{path}: {META_FILE} does not match the metadata inside {EPISODES_FILE} "
                                  "(an interrupted write?); write the dataset again")
        meta = stored
    meta = meta or {}
    q = real_array(z["q"], f"{npz_path}: 'q'")
    ee = real_array(z["ee"], f"{npz_path}: 'ee'") if "ee" in z else None
    params = real_array(z["params"], f"{npz_path}: 'params'") if "params" in z else None
    label = z.get("label")
    check_set(q, ee, label, params, meta, npz_path)
    return TrajectorySet(q=q, ee=ee, label=label, params=params, meta=meta)
