"""The trajectory-set format on disk, shared by datasets, samples and compositions.

A trajectory set is either a dataset directory (``episodes.npz`` + ``meta.json``) or a single
``.npz`` file. Both hold ``q`` (N, L+1, 7) joint positions with q0 first and ``ee`` (N, L+1, 3)
end-effector positions; ``label`` (N,) and ``params`` are optional. A single ``.npz`` file keeps
its metadata as a JSON string under the key ``meta``. Other formats (a LeRobot export) are read
through the readers registered in :mod:`motioncomp.trajectories.readers`.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.faults import fault_point
from motioncomp.runtime.files import (atomic_save_npz, atomic_write_json, json_default, parse_json, read_json,
                                      remove_stale_temporaries)
from motioncomp.trajectories.checks import check_meta, check_set, real_array
from motioncomp.trajectories.readers import read_registered
from motioncomp.trajectories.trajectory_set import TrajectorySet

EPISODES_FILE = "episodes.npz"
META_FILE = "meta.json"
META_LIMIT = 64 << 20  # bytes read at most of a meta.json (ours are a few kB)


def save_trajectories(path: Path, traj: TrajectorySet) -> None:
    """Save a trajectory set as one ``.npz`` (metadata embedded), or as a dataset dir if ``path`` has no suffix.

    A dataset dir's ``episodes.npz`` embeds the metadata too, and is written before ``meta.json``
    (its readable copy): a kill between the two leaves arrays whose own metadata disagrees with the
    stale ``meta.json``, which :func:`load_trajectories` rejects, or (in a fresh dir) a whole set.
    """
    path = Path(path)
    try:  # never write a set that load_trajectories would refuse (a sampler that diverged to NaN, say)
        check_set(real_array(traj.q, "'q'"), traj.ee, traj.label, traj.params, check_meta(traj.meta, path), path)
    except MotioncompError as e:
        raise MotioncompError(f"not writing {path}: {e}") from None
    arrays = {"q": traj.q}
    for name in ("ee", "label", "params"):
        if getattr(traj, name) is not None:
            arrays[name] = getattr(traj, name)
    arrays["meta"] = np.array(json.dumps(traj.meta, default=json_default))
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
                out["meta"] = parse_json(str(z["meta"]), f"corrupt trajectory file {npz_path}: its 'meta'")
            return out
    except PermissionError:
        raise MotioncompError(f"cannot read trajectory file {npz_path}: permission denied") from None
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, json.JSONDecodeError, KeyError) as e:
        # numpy's own text for a non-npz file suggests unpickling it: never do that with an unknown file.
        reason = "not a valid .npz archive" if "pickle" in str(e) else str(e).splitlines()[0] if str(e) else type(e).__name__
        raise MotioncompError(f"corrupt trajectory file {npz_path}: {reason}") from None


def _checked(ts: TrajectorySet, where: Path) -> TrajectorySet:
    """A set a registered reader returned, put through the same checks as the native format's."""
    meta = check_meta(ts.meta, where)
    q = real_array(ts.q, f"{where}: 'q'")
    ee = None if ts.ee is None else real_array(ts.ee, f"{where}: 'ee'")
    params = None if ts.params is None else real_array(ts.params, f"{where}: 'params'")
    label = None if ts.label is None else np.asarray(ts.label)
    check_set(q, ee, label, params, meta, where)
    return TrajectorySet(q=q, ee=ee, label=label, params=params, meta=meta)


def load_trajectories(path: Path) -> TrajectorySet:
    """Load a dataset directory, a trajectory ``.npz`` or a set in a registered format (a LeRobot export),
    validated (:mod:`motioncomp.trajectories.checks`); one-line errors."""
    path = Path(path)
    if (other := read_registered(path)) is not None:
        return _checked(other, path)
    npz_path = path / EPISODES_FILE if path.is_dir() else path
    if not npz_path.is_file():
        raise MotioncompError(f"no trajectory set at {path} (expected a dataset dir with {EPISODES_FILE} or a .npz file)")
    z = _read_npz(npz_path)
    meta = check_meta(z.get("meta"), npz_path) if "meta" in z else None
    if path.is_dir() and (path / META_FILE).exists():
        stored = check_meta(read_json(path / META_FILE, META_LIMIT, "dataset meta.json"), path / META_FILE)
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
