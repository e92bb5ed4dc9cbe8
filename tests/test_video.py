"""Offscreen rendering: frames change as the arm moves, and the MP4 reads back."""

import numpy as np
import pytest

from motioncomp.robot.fr3 import home_qpos
from motioncomp.runtime.errors import MotioncompError


def _two_tiles(T: int = 6) -> np.ndarray:
    s = np.linspace(0, 1, T)[:, None]
    h = home_qpos()
    return np.stack([h + s * np.array([0.6, 0.2, 0, 0.3, 0, 0.2, 0]), h + s * np.array([-0.6, 0, 0, 0, 0, 0, 0])])


@pytest.mark.slow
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


def _tile_stats(frame: np.ndarray) -> dict:
    """The fraction of arm pixels (light grey to white; the floor is dark blue) and the count of path pixels (orange)."""
    f = frame.astype(int)
    white = (f.min(-1) > 120).mean()
    orange = ((f[..., 0] > 200) & (f[..., 1] > 60) & (f[..., 1] < 170) & (f[..., 2] < 80)).sum()
    return {"white": white, "orange": orange}


@pytest.mark.slow
def test_camera_frames_the_arm_and_the_path():
    from motioncomp.robot.fr3 import home_qpos
    from motioncomp.viz.video import render_frames

    q = _two_tiles(T=8)[:1]
    frames = render_frames(q, width=160, height=120)
    last = _tile_stats(frames[-1])
    # The arm covers a good part of the tile (about 5% with the old fixed camera, 14% now).
    assert last["white"] > 0.10
    # Every point of the arm stays inside the tile: no white on the border rows and columns.
    border = np.concatenate([e.reshape(-1, 3) for e in (frames[:, 0], frames[:, -1], frames[:, :, 0], frames[:, :, -1])])
    assert (border.min(-1) > 120).mean() < 0.02
    # The traced path grows: more orange at the end than at the start.
    assert last["orange"] > _tile_stats(frames[1])["orange"] + 20
    still = render_frames(np.repeat(home_qpos()[None, None], 3, 1), width=160, height=120)
    assert _tile_stats(still[-1])["orange"] < last["orange"]


@pytest.mark.slow
def test_labels_are_drawn_into_each_tile():
    from motioncomp.viz.video import render_frames

    q = _two_tiles(T=3)
    plain = render_frames(q, width=160, height=120)
    labelled = render_frames(q, width=160, height=120, labels=["AB product · ddpm", "AB product · ula"])
    diff = np.abs(plain.astype(int) - labelled.astype(int)).max(-1)
    for k in range(2):
        tile = diff[:, :, k * 160 : (k + 1) * 160]
        assert tile[:, :20, :100].mean() > 10  # the label box at the top left changed
        assert tile[:, 40:].max() == 0  # and nothing else
    with pytest.raises(MotioncompError, match="labels"):
        render_frames(q, width=160, height=120, labels=["one"])


def test_view_angles_follow_the_motion():
    from motioncomp.viz.framing import ELEVATION, fit_camera, view_angles

    t = np.linspace(0, 0.3, 10)[:, None]
    along_x = (np.array([0.5, 0, 0.4]) + t * np.array([1.0, 0, 0]))[None]
    az, el = view_angles(along_x)
    # Motion along x is watched from the front-side (-y): forward has +y and -x parts; flat motion, highest view.
    assert np.sin(np.radians(az)) > 0.5 and np.cos(np.radians(az)) < 0 and el == pytest.approx(-ELEVATION[1])
    along_y = (np.array([0.5, 0, 0.4]) + t * np.array([0, 1.0, 0]))[None]
    az_y, _ = view_angles(along_y)
    assert np.cos(np.radians(az_y)) < -0.99  # from straight in front, looking back toward the robot
    up = (np.array([0.5, 0, 0.4]) + t * np.array([0, 0, 1.0]))[None]
    assert view_angles(up)[1] == pytest.approx(-ELEVATION[0])
    # fit_camera: a cube of points 1 m wide fits exactly inside a 45° view with the margin asked for.
    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    lookat, dist = fit_camera(cube, 90.0, 0.0, aspect=1.0, pad=0.0, fill=1.0)
    np.testing.assert_allclose(lookat[[0, 2]], [0.5, 0.5], atol=1e-6)
    # Seen along +y, the near face (y=0) is 1 m wide at depth dist - 0.5: it just fills the view.
    assert dist - 0.5 == pytest.approx(0.5 / np.tan(np.radians(22.5)), rel=1e-3)


def test_a_table_on_the_floor_is_not_drawn_but_one_below_it_is():
    """Two coplanar planes flicker in a render, so a table within 5 mm of the floor is hidden; physics keeps it."""
    from motioncomp.scene import Scene, Sphere
    from motioncomp.scene.mjmodel import TABLE_GEOM, scene_model
    from motioncomp.viz.video import hide_table_on_floor

    ball = (Sphere((0.5, 0.0, 0.3), 0.03),)
    for table, visible in ((0.0, False), (-0.002, False), (-0.1, True)):
        scene = Scene(ball, table)
        model = hide_table_on_floor(scene_model(scene), scene)
        g = model.geom(TABLE_GEOM).id
        assert (model.geom_rgba[g, 3] > 0) == visible
        assert model.geom_contype[g] == scene_model(scene).geom_contype[g]  # only its colour changes
