"""Offscreen MP4 videos of FR3 joint trajectories, rendered with ``mujoco.Renderer``.

Each video tiles a few trajectories side by side. One camera, shared by the tiles so they
compare, frames the arm over every frame and the end-effector paths (:mod:`motioncomp.viz.framing`).
Each tile shows the path still to come as a thin pale line, the path traced so far as a thick
bright one with a ball at the end effector, and a label saying what it shows. Needs an OpenGL
backend: ``MUJOCO_GL=egl`` works headless (on a CPU with Debian's ``libegl1 libegl-mesa0
libgl1-mesa-dri``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import numpy as np

from motioncomp.robot.fr3 import DOF, SCENE_ENTRY, load_fr3
from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.faults import fault_point
from motioncomp.runtime.files import remove_stale_temporaries, temp_name
from motioncomp.viz.framing import fit_camera, make_camera, view_angles

TRACE_RGBA = np.array([1.0, 0.4, 0.0, 1.0], dtype=np.float32)  # path traced so far
AHEAD_RGBA = np.array([0.95, 0.9, 0.75, 0.55], dtype=np.float32)  # path still to come
TIP_RGBA = np.array([1.0, 0.85, 0.0, 1.0], dtype=np.float32)  # the end effector now
TRACE_WIDTH = 0.007  # capsule radius per metre of camera distance


def _geom(scene, kind, rgba: np.ndarray, emission: float):
    """The next free user geom of ``scene`` initialised as ``kind``, or None when the scene is full."""
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return None
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, kind, np.zeros(3), np.zeros(3), np.eye(3).flatten(), rgba)
    g.emission = emission
    scene.ngeom += 1
    return g


def add_path(scene, points: np.ndarray, radius: float, rgba: np.ndarray, emission: float = 0.5) -> None:
    """Append a polyline of capsules through ``points`` (n, 3) to the scene's user geoms (as many as fit)."""
    import mujoco

    for a, b in zip(points[:-1], points[1:]):
        if np.allclose(a, b):
            continue
        g = _geom(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, rgba, emission)
        if g is None:
            return
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, a.astype(np.float64), b.astype(np.float64))


def add_ball(scene, centre: np.ndarray, radius: float, rgba: np.ndarray) -> None:
    """Append a sphere at ``centre`` to the scene's user geoms (if one fits)."""
    import mujoco

    g = _geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, rgba, 0.6)
    if g is not None:
        g.size[:] = radius
        g.pos[:] = centre


LABEL_FILL = (20, 24, 31, 190)  # the tile labels' dark box


def label_overlay(text: str, width: int, height: int, fill: tuple[int, int, int, int] = LABEL_FILL,
                  bottom: bool = False) -> np.ndarray:
    """An RGBA overlay (height, width, 4) float in [0, 1]: ``text`` in white on a box of ``fill`` at the top left
    (the bottom left with ``bottom``)."""
    from PIL import Image, ImageDraw, ImageFont

    size = max(9, height // 16)
    font = ImageFont.load_default(size=size)
    img = Image.new("RGBA", (width, height), (0, 0, 0, 0))
    draw = ImageDraw.Draw(img)
    box = draw.textbbox((0, 0), text, font=font)
    m = max(2, size // 3)
    top = height - box[3] - 2 * m if bottom else 0
    draw.rectangle((0, top, min(width, box[2] + 2 * m), top + box[3] + 2 * m), fill=fill)
    draw.text((m, top + m), text, font=font, fill=(255, 255, 255, 255))
    return np.asarray(img, dtype=np.float32) / 255.0


def composite(frame: np.ndarray, overlay: np.ndarray) -> np.ndarray:
    """``frame`` (H, W, 3) uint8 under the RGBA ``overlay`` (H, W, 4) float in [0, 1]."""
    a = overlay[..., 3:]
    return (frame * (1 - a) + 255.0 * overlay[..., :3] * a).round().astype(np.uint8)


def _corners(model) -> tuple[np.ndarray, np.ndarray]:
    """The arm's geoms (not the floor) and the 8 corners of each one's bounding box in its own frame, (n, 8, 3)."""
    geoms = np.flatnonzero(model.geom_bodyid > 0)
    centre, half = model.geom_aabb[geoms, :3], model.geom_aabb[geoms, 3:]
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
    return geoms, centre[:, None] + signs[None] * half[:, None]


def _kinematics(model, data, q: np.ndarray, site: int) -> tuple[np.ndarray, np.ndarray]:
    """End-effector paths (K, T, 3), and the corners of the arm's geoms' bounding boxes (K, T, n, 3)."""
    import mujoco

    K, T, _ = q.shape
    geoms, corners = _corners(model)
    ee, arm = np.zeros((K, T, 3)), np.zeros((K, T, corners.shape[0] * 8, 3))
    for k in range(K):
        for i in range(T):
            data.qpos[:DOF] = q[k, i]
            mujoco.mj_kinematics(model, data)
            rot = data.geom_xmat[geoms].reshape(-1, 3, 3)
            world = np.einsum("gij,gcj->gci", rot, corners) + data.geom_xpos[geoms][:, None]
            ee[k, i], arm[k, i] = data.site_xpos[site], world.reshape(-1, 3)
    return ee, arm


def _check(q: np.ndarray, labels: Sequence[str] | None) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    q = q[None] if q.ndim == 2 else q
    if q.ndim != 3 or q.shape[-1] != DOF:
        raise MotioncompError(f"render_frames expects joint trajectories (K, T, {DOF}), got {q.shape}")
    if labels is not None and len(labels) != len(q):
        raise MotioncompError(f"{len(labels)} labels for {len(q)} trajectories")
    return q


def hide_table_on_floor(model, scene, within: float = 0.005):
    """``model`` with the scene's table plane made invisible where it lies within ``within`` m of the floor (z = 0):
    two coplanar planes flicker in the render; the floor already shows where the table is."""
    from motioncomp.scene.mjmodel import TABLE_GEOM

    if scene.table is not None and abs(scene.table) < within:
        model.geom_rgba[model.geom(TABLE_GEOM).id, 3] = 0.0
    return model


def render_frames(q: np.ndarray, width: int = 320, height: int = 240,
                  labels: Sequence[str] | None = None, scene=None) -> np.ndarray:
    """Frames (T, height, K*width, 3) uint8 for K trajectories ``q`` (K, T, 7) tiled side by side.

    ``labels`` (one per trajectory) are drawn into the top left of each tile; a ``scene``
    (:class:`motioncomp.scene.Scene`) draws its obstacles and table in every tile.
    """
    import mujoco

    from motioncomp.scene.mjmodel import scene_model

    q = _check(q, labels)
    arm_model = load_fr3(SCENE_ENTRY)  # the camera frames the arm alone, not the table plane or obstacles
    model = arm_model if scene is None or scene.empty else hide_table_on_floor(scene_model(scene), scene)
    data = mujoco.MjData(model)
    try:
        renderer = mujoco.Renderer(model, height, width, max_geom=10000)
    except Exception as e:  # no GL context available
        gl = os.environ.get("MUJOCO_GL", "unset")
        raise MotioncompError(f"cannot create an offscreen renderer (MUJOCO_GL={gl}): {e}") from None
    K, T, _ = q.shape
    ee, arm = _kinematics(arm_model, mujoco.MjData(arm_model), q, arm_model.site("attachment_site").id)
    az, el = view_angles(ee)
    lookat, dist = fit_camera(np.concatenate([arm.reshape(-1, 3), ee.reshape(-1, 3)]), az, el,
                              width / height, fovy=float(model.vis.global_.fovy), pad=0.02)
    cam, r = make_camera(lookat, dist, az, el), TRACE_WIDTH * dist
    overlays = [label_overlay(t, width, height) for t in labels] if labels else None
    frames = np.zeros((T, height, K * width, 3), dtype=np.uint8)
    try:
        for k in range(K):
            for i in range(T):
                data.qpos[:DOF] = q[k, i]
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=cam)
                # Shadows and reflections cost ~4x per frame in software GL and add nothing here.
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
                add_path(renderer.scene, ee[k, i:], 0.4 * r, AHEAD_RGBA, 0.3)
                add_path(renderer.scene, ee[k, : i + 1], r, TRACE_RGBA)
                add_ball(renderer.scene, ee[k, i], 2.2 * r, TIP_RGBA)
                img = renderer.render()
                frames[i, :, k * width : (k + 1) * width] = composite(img, overlays[k]) if overlays else img
    finally:
        renderer.close()
    return frames


def write_video(path: Path, q: np.ndarray, fps: float = 20.0, width: int = 320, height: int = 240,
                labels: Sequence[str] | None = None, scene=None) -> Path:
    """Render trajectories ``q`` (K, T, 7) to an H.264 MP4 at ``path`` (written atomically), tiles labelled,
    in ``scene`` when given."""
    return write_frames(path, render_frames(q, width=width, height=height, labels=labels, scene=scene), fps)


def write_frames(path: Path, frames: np.ndarray, fps: float) -> Path:
    """Frames (T, H, W, 3) uint8 as an H.264 MP4 at ``path``, written atomically (a temporary file renamed)."""
    import imageio.v2 as iio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path.parent, (path.name,))  # left by a killed writer of this video
    tmp = temp_name(path, f".tmp{path.suffix}")  # the suffix tells imageio the container
    try:
        with iio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8) as writer:
            for frame in frames:
                writer.append_data(frame)
        fault_point(f"atomic:{path.name}")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
