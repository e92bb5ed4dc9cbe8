"""Real-time MP4 of simulated FR3 executions: the 1 kHz physics record resampled to the video's frame rate."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.viz.video import write_video


def realtime_frames(q: np.ndarray, length: np.ndarray, dt: float, fps: float) -> np.ndarray:
    """States of K streams ``q`` (K, T, 7) sampled every 1/``fps`` s up to the longest ``length``."""
    if not (np.isfinite(fps) and fps > 0):
        raise MotioncompError(f"fps must be positive, got {fps}")
    frames = int(np.floor((int(np.max(length)) - 1) * dt * fps + 1e-9)) + 1
    index = np.round(np.arange(frames) / (fps * dt)).astype(int)
    return q[:, np.minimum(index, q.shape[1] - 1)]


def stream_labels(length: np.ndarray, dt: float, names: Sequence[str] | None = None) -> list[str]:
    """One tile label per stream: its name (default ``#i``) and the executed duration, e.g. ``#0, 0.95 s``."""
    names = [f"#{i}" for i in range(len(length))] if names is None else list(names)
    return [f"{name}, {(int(n) - 1) * dt:.2f} s" for name, n in zip(names, length)]


def write_physics_video(path: Path, q: np.ndarray, length: np.ndarray, dt: float, count: int = 4,
                        fps: float = 30.0, width: int = 320, height: int = 240,
                        max_seconds: float | None = None, labels: Sequence[str] | None = None, scene=None) -> Path:
    """Render the first ``count`` simulated streams ``q`` (N, T, 7) side by side, in real time, to ``path``;
    ``max_seconds`` cuts the video (and every stream) after that many seconds; ``labels`` (one per rendered
    stream) go into the top left of each tile; a ``scene``'s obstacles and table are drawn."""
    if count < 1:
        raise MotioncompError(f"the video needs at least one trajectory, got count={count}")
    q, length = np.asarray(q)[:count], np.asarray(length)[:count]
    if max_seconds is not None:
        length = np.minimum(length, int(max_seconds / dt) + 1)
    return write_video(path, realtime_frames(q, length, dt, fps), fps=fps, width=width, height=height,
                       labels=None if labels is None else list(labels)[:count], scene=scene)
