"""Real-time MP4 of simulated FR3 executions: the 1 kHz physics record resampled to the video's frame rate.

In a scene, a stream whose arm touches an obstacle or the table is held at the state of its first contact for
the rest of its tile, which gets a red border and a red "contact at 1.23 s" label from that frame on: what the
physics does after a collision (the impedance controller pushing against the obstacle, the arm folding away)
is not the motion being judged, and shown on, it looks like a fault of the simulator.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.viz.video import composite, label_overlay, render_frames, write_frames

CONTACT_FILL = (200, 30, 30, 230)  # the contact label's box
CONTACT_RGB = (220, 30, 30)  # the held tile's border
BORDER_PX = 3


def frame_steps(length: np.ndarray, dt: float, fps: float) -> np.ndarray:
    """The record step (F,) that each video frame shows: one every 1/``fps`` s up to the longest ``length``."""
    if not (np.isfinite(fps) and fps > 0):
        raise MotioncompError(f"fps must be positive, got {fps}")
    frames = int(np.floor((int(np.max(length)) - 1) * dt * fps + 1e-9)) + 1
    return np.round(np.arange(frames) / (fps * dt)).astype(int)


def realtime_frames(q: np.ndarray, length: np.ndarray, dt: float, fps: float,
                    contacts: Sequence[int | None] | None = None) -> np.ndarray:
    """States of K streams ``q`` (K, T, 7) sampled every 1/``fps`` s up to the longest ``length``; a stream with a
    first-contact step in ``contacts`` shows that step's state in every frame from it on (held)."""
    q = np.asarray(q)
    steps = np.minimum(frame_steps(length, dt, fps), q.shape[1] - 1)
    index = np.tile(steps, (len(q), 1))
    for k, c in enumerate(contacts or ()):
        if c is not None:
            index[k] = np.minimum(index[k], c)
    return q[np.arange(len(q))[:, None], index]


def contact_frame(steps: np.ndarray, contact: int | None) -> int | None:
    """The first frame whose step (``steps``, :func:`frame_steps`) is at or after the ``contact`` step, or None."""
    if contact is None or not (steps >= contact).any():
        return None
    return int(np.argmax(steps >= contact))


def first_contacts(scene, q: np.ndarray, length: np.ndarray,
                   collided: Sequence[bool] | None = None) -> list[int | None]:
    """Per stream of ``q`` (K, T, 7): the step of its first state among its first ``length`` whose arm (the MuJoCo
    collision meshes, :class:`~motioncomp.scene.collide.SceneChecker`) touches an obstacle or the table of
    ``scene``, or None; streams ``collided`` says the physics saw no contact in are not checked."""
    if scene is None or scene.empty:
        return [None] * len(q)
    from motioncomp.scene.collide import SceneChecker

    checker = SceneChecker(scene)
    return [None if collided is not None and not collided[k] else checker.first_contact(q[k, : int(n)])
            for k, n in enumerate(length)]


def mark_contacts(frames: np.ndarray, starts: Sequence[int | None], texts: Sequence[str], width: int) -> np.ndarray:
    """Frames (F, H, K*width, 3) with tile k's frames from ``starts[k]`` on bordered red and labelled ``texts[k]``
    at the bottom left (in place; returned)."""
    height = frames.shape[1]
    for k, (start, text) in enumerate(zip(starts, texts)):
        if start is None:
            continue
        overlay = label_overlay(text, width, height, fill=CONTACT_FILL, bottom=True)
        tile = frames[start:, :, k * width:(k + 1) * width]
        tile[:] = composite(tile, overlay)
        b = BORDER_PX
        for edge in (tile[:, :b], tile[:, -b:], tile[:, :, :b], tile[:, :, -b:]):
            edge[:] = CONTACT_RGB
    return frames


def stream_labels(length: np.ndarray, dt: float, names: Sequence[str] | None = None) -> list[str]:
    """One tile label per stream: its name (default ``#i``) and the executed duration, e.g. ``#0, 0.95 s``."""
    names = [f"#{i}" for i in range(len(length))] if names is None else list(names)
    return [f"{name}, {(int(n) - 1) * dt:.2f} s" for name, n in zip(names, length)]


def physics_frames(q: np.ndarray, length: np.ndarray, dt: float, count: int = 4, fps: float = 30.0,
                   width: int = 320, height: int = 240, max_seconds: float | None = None,
                   labels: Sequence[str] | None = None, scene=None,
                   collided: Sequence[bool] | None = None) -> tuple[np.ndarray, list[float | None]]:
    """The frames (F, height, K*width, 3) of :func:`write_physics_video` and each tile's first-contact time (s, or
    None); ``collided`` (per stream, e.g. the execution's ``obstacle_collision`` records) skips the contact check of
    streams the physics saw touch nothing."""
    if count < 1:
        raise MotioncompError(f"the video needs at least one trajectory, got count={count}")
    q, length = np.asarray(q)[:count], np.asarray(length)[:count]
    if max_seconds is not None:
        length = np.minimum(length, int(max_seconds / dt) + 1)
    contacts = first_contacts(scene, q, length, None if collided is None else list(collided)[:count])
    frames = render_frames(realtime_frames(q, length, dt, fps, contacts), width=width, height=height,
                           labels=None if labels is None else list(labels)[:count], scene=scene)
    steps = frame_steps(length, dt, fps)
    times = [None if c is None else c * dt for c in contacts]
    mark_contacts(frames, [contact_frame(steps, c) for c in contacts],
                  ["" if t is None else f"contact at {t:.2f} s" for t in times], width)
    return frames, times


def write_physics_video(path: Path, q: np.ndarray, length: np.ndarray, dt: float, count: int = 4,
                        fps: float = 30.0, width: int = 320, height: int = 240,
                        max_seconds: float | None = None, labels: Sequence[str] | None = None, scene=None,
                        collided: Sequence[bool] | None = None) -> Path:
    """Render the first ``count`` simulated streams ``q`` (N, T, 7) side by side, in real time, to ``path``;
    ``max_seconds`` cuts the video (and every stream) after that many seconds; ``labels`` (one per rendered
    stream) go into the top left of each tile; a ``scene``'s obstacles and table are drawn, and a stream that
    touches one is held at its first contact, marked (:func:`physics_frames`)."""
    frames, _ = physics_frames(q, length, dt, count, fps, width, height, max_seconds, labels, scene, collided)
    return write_frames(path, frames, fps)
