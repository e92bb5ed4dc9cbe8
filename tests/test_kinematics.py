"""Forward kinematics against MuJoCo's mj_kinematics."""

import mujoco
import numpy as np
import pytest

from motioncomp.robot.fr3 import EE_SITE, joint_limits, load_fr3
from motioncomp.robot.kinematics import ForwardKinematics, default_fk
from motioncomp.runtime.errors import MotioncompError


def _mujoco_reference(model, q):
    data = mujoco.MjData(model)
    xpos, site_pos, site_mat = [], [], []
    for qi in q:
        data.qpos[:] = qi
        mujoco.mj_kinematics(model, data)
        xpos.append(data.xpos.copy())
        site_pos.append(data.site_xpos.copy())
        site_mat.append(data.site_xmat.reshape(-1, 3, 3).copy())
    return np.array(xpos), np.array(site_pos), np.array(site_mat)


def test_matches_mj_kinematics_on_random_configurations():
    model = load_fr3()
    lo, hi = joint_limits()
    q = np.random.default_rng(0).uniform(lo, hi, (100, 7))
    xpos, site_pos, site_mat = _mujoco_reference(model, q)
    fk = default_fk()
    site = model.site(EE_SITE).id
    ee, rot = fk.ee_pose(q)
    np.testing.assert_allclose(fk.body_positions(q), xpos, atol=1e-10, rtol=0)
    np.testing.assert_allclose(ee, site_pos[:, site], atol=1e-10, rtol=0)
    np.testing.assert_allclose(rot, site_mat[:, site], atol=1e-10, rtol=0)
    np.testing.assert_allclose(fk.ee(q), ee, atol=0, rtol=0)
    names = list(fk.body_names)
    pts = fk.points(q)
    for k, name in enumerate(fk.control_point_names[:-1]):
        np.testing.assert_allclose(pts[:, k], xpos[:, names.index(name)], atol=1e-10, rtol=0)
    np.testing.assert_allclose(pts[:, -1], ee, atol=0, rtol=0)


def test_control_points_drop_fixed_and_coincident_origins():
    fk = default_fk()
    assert fk.control_point_names == ("fr3_link3", "fr3_link4", "fr3_link5", "fr3_link7", EE_SITE)
    lo, hi = joint_limits()
    q = np.random.default_rng(1).uniform(lo, hi, (50, 7))
    all_pos = fk.body_positions(q)
    names = list(fk.body_names)
    for fixed in ("fr3_link0", "fr3_link1", "fr3_link2"):  # the shoulder never moves
        assert np.ptp(all_pos[:, names.index(fixed)], axis=0).max() < 1e-12
    np.testing.assert_allclose(all_pos[:, names.index("fr3_link6")], all_pos[:, names.index("fr3_link5")], atol=1e-12)
    pts = fk.points(q)
    assert np.ptp(pts, axis=0).min(axis=-1).min() > 1e-3  # every kept point moves


def test_batch_shapes_and_torch_input():
    fk = default_fk()
    q = np.random.default_rng(2).uniform(*joint_limits(), (3, 4, 5, 7))
    M = len(fk.control_point_names)
    assert fk.points(q).shape == (3, 4, 5, M, 3)
    assert fk.ee(q).shape == (3, 4, 5, 3)
    pos, rot = fk.ee_pose(q)
    assert rot.shape == (3, 4, 5, 3, 3)
    np.testing.assert_allclose(rot @ np.swapaxes(rot, -1, -2), np.broadcast_to(np.eye(3), rot.shape), atol=1e-12)
    np.testing.assert_allclose(fk.ee(q[1, 2, 3]), pos[1, 2, 3], atol=1e-15)
    assert fk.points(q[0, 0, 0]).shape == (M, 3)
    np.testing.assert_allclose(fk.points(q).reshape(-1, M, 3), fk.points(q.reshape(-1, 7)), atol=0)
    torch = pytest.importorskip("torch")
    np.testing.assert_allclose(fk.ee(torch.from_numpy(q)), pos, atol=0)


def test_bad_shape_is_one_line_error():
    with pytest.raises(MotioncompError, match=r"\(\.\.\., 7\)"):
        default_fk().ee(np.zeros((4, 6)))


def test_general_hinge_chain_with_tilted_axes_anchors_and_ref():
    xml = """<mujoco><worldbody>
      <body name="a" pos="0.1 0.2 0.3" quat="0.9 0.1 0.3 0.2">
        <joint name="j1" axis="1 2 0.5" pos="0.05 -0.02 0.1" ref="20"/><geom size="0.1"/>
        <body name="b" pos="0 0.3 0" euler="10 20 50">
          <joint name="j2" axis="0 -1 0" pos="0.1 0 0"/><geom size="0.1"/>
          <body name="c" pos="0.2 0 0"><geom size="0.1"/><site name="tip" pos="0.1 0.05 0" euler="15 5 10"/></body>
        </body>
      </body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    fk = ForwardKinematics(model, ee_site="tip")
    q = np.random.default_rng(3).uniform(-3, 3, (40, 2))
    xpos, site_pos, site_mat = _mujoco_reference(model, q)
    ee, rot = fk.ee_pose(q)
    np.testing.assert_allclose(fk.body_positions(q), xpos, atol=1e-12)
    np.testing.assert_allclose(ee, site_pos[:, 0], atol=1e-12)
    np.testing.assert_allclose(rot, site_mat[:, 0], atol=1e-12)
    assert fk.control_point_names == ("a", "b", "c", "tip")  # a swings about its offset anchor
