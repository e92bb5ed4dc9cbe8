"""Offscreen rendering: frames change as the arm moves, and the MP4 reads back."""

import numpy as np
import pytest

from motioncomp.errors import MotioncompError
from motioncomp.robot.fr3 import home_qpos


def _two_tiles(T: int = 6) -> np.ndarray:
    s = np.linspace(0, 1, T)[:, None]
    h = home_qpos()
    return np.stack([h + s * np.array([0.6, 0.2, 0, 0.3, 0, 0.2, 0]), h + s * np.array([-0.6, 0, 0, 0, 0, 0, 0])])


def test_render_frames_shape_and_motion():
    from motioncomp.viz.video import render_frames

    frames = render_frames(_two_tiles(), width=96, height=64)
    assert frames.shape == (6, 64, 192, 3) and frames.dtype == np.uint8
    # The arm moves, so the first and last frames differ in both tiles.
    diff = np.abs(frames[0].astype(int) - frames[-1].astype(int))
    assert diff[:, :96].mean() > 1.0 and diff[:, 96:].mean() > 1.0


def test_write_video_round_trip(tmp_path):
    import imageio.v2 as iio

    from motioncomp.viz.video import write_video

    path = write_video(tmp_path / "clip.mp4", _two_tiles(), fps=10, width=96, height=64)
    reader = iio.get_reader(path)
    frames = [f for f in reader]
    assert len(frames) == 6 and frames[0].shape == (64, 192, 3)
    assert not list(tmp_path.glob(".*tmp*"))  # the temp file was renamed away


def test_render_rejects_bad_shape():
    from motioncomp.viz.video import render_frames

    with pytest.raises(MotioncompError, match="joint trajectories"):
        render_frames(np.zeros((2, 5, 6)))
