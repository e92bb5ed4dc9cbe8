"""Physics videos in a scene: a stream that touches an obstacle is held at its first contact and marked red."""

import numpy as np
import pytest

from motioncomp.robot.fr3 import home_qpos
from motioncomp.robot.kinematics import default_fk
from motioncomp.scene import Scene, Sphere
from motioncomp.viz.physics_video import (CONTACT_RGB, contact_frame, first_contacts, frame_steps, mark_contacts,
                                          physics_frames, realtime_frames)


def _sweeps() -> tuple[np.ndarray, Scene]:
    """Two sweeps of joint 1 from home, opposite ways, and a ball on the first one's hand path at step 10."""
    s = np.linspace(0, 1, 17)[:, None]
    step = s * np.array([0.8, 0, 0, 0, 0, 0, 0])
    q = np.stack([home_qpos() + step, home_qpos() - step])
    return q, Scene((Sphere(tuple(default_fk().ee(q[0, 10])), 0.04),))


def test_frames_after_the_first_contact_repeat_the_contact_state():
    q = np.arange(2 * 101, dtype=float).reshape(2, 101, 1) * np.ones(7)  # state i of stream k is 101k + i
    steps = frame_steps(np.array([101, 61]), 0.01, 20.0)  # a frame every 5 steps
    held = realtime_frames(q, np.array([101, 61]), 0.01, 20.0, contacts=[42, None])
    free = realtime_frames(q, np.array([101, 61]), 0.01, 20.0)
    start = contact_frame(steps, 42)
    assert steps[start] == 45 and steps[start - 1] == 40  # the first frame at or after the contact
    np.testing.assert_array_equal(held[0, :start], free[0, :start])  # before it: as without a contact
    assert (held[0, start:] == q[0, 42]).all() and len(held[0, start:]) == len(steps) - start
    np.testing.assert_array_equal(held[1], free[1])  # the stream without a contact plays on
    assert contact_frame(steps, None) is None and contact_frame(steps, 101) is None  # past the video's end


def test_the_held_tile_gets_a_red_border_and_label_from_the_contact_frame():
    frames = np.zeros((4, 48, 128, 3), dtype=np.uint8)
    mark_contacts(frames, [2, None], ["contact at 0.27 s", ""], 64)
    assert not frames[:2].any() and not frames[:, :, 64:].any()  # before the contact, and the other tile
    for f in frames[2:]:
        assert (f[0, :64] == CONTACT_RGB).all() and (f[:, 63] == CONTACT_RGB).all()
        label = f[30:45, 3:40].astype(int)  # the label's box at the bottom left: red with white text
        assert ((label[..., 0] > 150) & (label[..., 1] < 80)).mean() > 0.3 and (label.min(-1) > 200).any()
        assert not f[10:20, 10:50].any()  # the rest of the tile as rendered


def test_first_contacts_are_the_first_touching_states_and_only_where_asked():
    from motioncomp.scene.collide import SceneChecker

    q, scene = _sweeps()
    first = first_contacts(scene, q, np.array([17, 17]))
    checker = SceneChecker(scene)
    assert first[1] is None and 0 < first[0] <= 10
    assert checker.touching(q[0, first[0]]) and not checker.touching(q[0, first[0] - 1])
    assert first_contacts(scene, q, np.array([first[0], 17])) == [None, None]  # the contact lies past its length
    assert first_contacts(scene, q, np.array([17, 17]), collided=[False, True]) == [None, None]
    assert first_contacts(None, q, np.array([17, 17])) == [None, None]


@pytest.mark.slow  # about 6 s on the loaded box: a tiny render of 17 frames in two tiles
def test_a_rendered_tile_stops_at_its_contact():
    q, scene = _sweeps()
    frames, times = physics_frames(q, np.array([17, 17]), 0.05, count=2, fps=20.0, width=64, height=48,
                                   labels=["raw", "other"], scene=scene)
    start = contact_frame(frame_steps(np.array([17, 17]), 0.05, 20.0), round(times[0] / 0.05))
    assert times[1] is None and frames.shape == (17, 48, 128, 3)
    raw, other = frames[:, :, :64].astype(int), frames[:, :, 64:].astype(int)
    assert all(np.array_equal(raw[start], f) for f in raw[start + 1:])  # held
    assert np.abs(raw[start] - raw[start - 1]).mean() > 1 and np.abs(other[-1] - other[start]).mean() > 1
    assert (frames[start:, 0, :64] == CONTACT_RGB).all() and not (frames[:start, 0, :64] == CONTACT_RGB).all()
