"""Import demonstrations recorded elsewhere as a motioncomp dataset that train, plot, evaluate and fit take.

Episodes (:mod:`motioncomp.export.demo_readers`) are checked (FR3 dof, finite values, finite and
strictly increasing times, at least two frames: one-line errors naming the episode), optionally cut
into motions at rest, trimmed and checked against the FR3's joint limits
(:mod:`motioncomp.export.import_steps`: a piece that leaves them is rejected and counted, with its
first violation, in ``meta["import"]``), resampled to L+1 states (:func:`resample`), and written,
atomically, with ``motioncomp.trajectories.save_trajectories``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.export.demo_readers import Episode, detect_format, read_episodes
from motioncomp.export.import_steps import ImportOptions
from motioncomp.export.recording import check_radians
from motioncomp.robot.fr3 import DOF, ROBOT_NAME
from motioncomp.runtime.errors import MotioncompError
from motioncomp.trajectories import TrajectorySet, save_trajectories

UNIFORM_TOLERANCE = 1e-6  # relative to the duration: float32 timestamps of evenly timed frames


def check_episode(index: int, t: np.ndarray, q: np.ndarray) -> None:
    """One-line errors for an episode that is not FR3 joint positions at finite, strictly increasing times."""
    if q.ndim != 2 or q.shape[1] != DOF:
        raise MotioncompError(f"episode {index}: the state has {q.shape[-1] if q.ndim else 0} values per frame; "
                              f"the FR3 has {DOF} joints")
    if len(t) != len(q) or len(q) < 2:
        raise MotioncompError(f"episode {index}: needs at least 2 frames with one time each, got {len(q)}")
    if not np.isfinite(t).all():
        raise MotioncompError(f"episode {index}: timestamp {int(np.flatnonzero(~np.isfinite(t))[0])} is NaN or infinite")
    if np.any(np.diff(t) <= 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise MotioncompError(f"episode {index}: times are not strictly increasing ({t[k]:g} s then {t[k + 1]:g} s "
                              f"at frames {k} and {k + 1})")
    if not np.isfinite(q).all():
        k, j = np.argwhere(~np.isfinite(q))[0]
        raise MotioncompError(f"episode {index}: joint {j + 1} is {q[k, j]} at frame {k} (t = {t[k]:g} s)")
    check_radians(q, [str(j + 1) for j in range(DOF)], f"episode {index}", "convert them to radians")


def resample(t: np.ndarray, q: np.ndarray, horizon: int, how: str = "time") -> np.ndarray:
    """``q`` (K, dof) at L+1 = ``horizon`` + 1 points, by linear interpolation between frames.

    ``time``: points equally spaced in time from the first to the last frame. ``arc``: equally
    spaced in joint-space arc length (Σ ‖Δq‖), so the states are evenly spread along the path
    whatever its timing; an episode that does not move gives its first state L+1 times. By time,
    an episode of exactly L+1 frames evenly timed (to :data:`UNIFORM_TOLERANCE`) is kept as it is.
    """
    if how == "time":
        s, grid = t, np.linspace(t[0], t[-1], horizon + 1)
        if len(t) == horizon + 1 and np.abs(t - grid).max() <= UNIFORM_TOLERANCE * (t[-1] - t[0]):
            return q.copy()  # already L+1 evenly timed frames (float32 timestamps are only near the grid)
    elif how == "arc":
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
        if s[-1] == 0:
            return np.repeat(q[:1], horizon + 1, axis=0)
        keep = np.concatenate([[True], np.diff(s) > 0])  # frames at rest add no arc length
        s, q = s[keep], q[keep]
        grid = np.linspace(0.0, s[-1], horizon + 1)
    else:
        raise MotioncompError(f"unknown --resample '{how}' (choose time or arc)")
    out = np.stack([np.interp(grid, s, q[:, j]) for j in range(q.shape[1])], axis=1)
    out[0], out[-1] = q[0], q[-1]  # the ends exactly
    return out


def _horizon(episodes: Sequence[Episode], horizon: int | None) -> int:
    if horizon is not None:
        if horizon < 1:
            raise MotioncompError(f"--horizon must be >= 1, got {horizon}")
        return horizon
    frames = {len(q) for _, q in episodes}
    if len(frames) != 1:
        raise MotioncompError(f"episodes have {min(frames)} to {max(frames)} frames; pass --horizon L to resample them")
    return frames.pop() - 1


def _read(source: Path, opts: ImportOptions) -> tuple[list[Episode], dict, list[str], dict]:
    """The joint episodes of ``source``, what was read, and (for ``--ee``) the IK's notes and counts."""
    fmt = opts.fmt or detect_format(source)
    if opts.ee is None:
        episodes, described = read_episodes(source, fmt, opts.state_key, **opts.table_options())
        notes, counts = [], {}
    else:
        from motioncomp.export.ee_readers import read_ee_episodes
        from motioncomp.export.ee_tracking import track_episodes

        ee, described = read_ee_episodes(source, fmt, opts.state_key, opts.table_options(), opts.ee.columns)
        episodes, notes, counts = track_episodes(ee, opts.ee) if ee else ([], [], {})
        described = {**described, "ee_tolerance_m": opts.ee.tolerance}
    if not episodes:
        raise MotioncompError(f"{source} holds no episodes")
    if opts.robot == "fr3" and all(c.startswith("panda_") for c in described.get("joint_columns") or ["-"]):
        notes.append("the joint columns are a Panda's: --robot panda names how its joint ranges differ from the FR3's")
    return episodes, described, notes, counts


def demonstrations(source: Path, opts: ImportOptions | None = None) -> TrajectorySet:
    """The episodes of ``source`` as a trajectory set of L+1 states each (``opts.horizon`` L: default, the
    episodes' own), split, trimmed and limit-checked as ``opts`` says (:mod:`motioncomp.export.import_steps`).

    ``meta`` records the source, dt (the median episode duration / L), and under ``import`` the
    format, columns and units, resampling, the counts (episodes, segments, trimmed frames, rejected)
    and ``notes``: what the import did, one line each, as the command prints them.
    """
    from motioncomp.export.import_steps import select_pieces

    opts = opts or ImportOptions()
    episodes, described, notes, counts = _read(Path(source), opts)
    for i, (t, q) in enumerate(episodes):
        check_episode(i, t, q)
    sel = select_pieces(episodes, opts)
    sel.notes[:0], sel.counts = notes, {**counts, **sel.counts}
    L = _horizon([(p.t, p.q) for p in sel.kept], opts.horizon)
    paths = np.stack([resample(p.t, p.q, L, opts.how) for p in sel.kept])
    durations = [p.t[-1] - p.t[0] for p in sel.kept]
    meta = {"robot": {"name": ROBOT_NAME, "dof": DOF}, "dt": float(np.median(durations)) / L,
            "L": L, "n": len(sel.kept), "spec": f"import({Path(source).name})", "source": str(Path(source).resolve()),
            "import": {**described, "resample": opts.how, "episodes": len(episodes), "robot": opts.robot,
                       "margin_rad": opts.margin, "kept": [p.name for p in sel.kept], **sel.counts,
                       "notes": sel.notes}}
    return TrajectorySet.from_joints(paths, meta=meta)


def import_demonstrations(source: Path, out: Path, opts: ImportOptions | None = None, *,
                          overwrite: bool = False) -> TrajectorySet:
    """:func:`demonstrations`, written at ``out`` (a dataset dir, or a .npz) atomically; the set is returned."""
    from motioncomp.export.atomic_dir import write_dir_atomically

    ts = demonstrations(source, opts)
    out = Path(out)
    if out.suffix == ".npz":
        save_trajectories(out, ts)  # an atomic file write
    else:
        write_dir_atomically(out, lambda tmp: save_trajectories(tmp, ts), overwrite=overwrite,
                             replaceable=lambda p: (p / "episodes.npz").is_file(), what="a dataset directory")
    return ts
