"""Offscreen MP4 videos of FR3 joint trajectories, rendered with ``mujoco.Renderer``.

Each video tiles a few trajectories side by side; every tile shows the arm and the end-effector
path traced so far. Needs an OpenGL backend: ``MUJOCO_GL=egl`` works headless (on a CPU with
Debian's ``libegl1 libegl-mesa0 libgl1-mesa-dri``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from motioncomp.errors import MotioncompError
from motioncomp.robot.fr3 import DOF, SCENE_ENTRY, load_fr3

TRACE_RGBA = np.array([0.95, 0.35, 0.1, 1.0], dtype=np.float32)


def _camera(lookat: np.ndarray):
    import mujoco

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance = 1.35
    cam.azimuth = 150.0
    cam.elevation = -22.0
    return cam


def _add_trace(scene, points: np.ndarray, radius: float = 0.006) -> None:
    """Append small spheres at ``points`` to the scene's user geoms (as many as fit)."""
    import mujoco

    for p in points:
        if scene.ngeom >= scene.maxgeom:
            break
        mujoco.mjv_initGeom(
            scene.geoms[scene.ngeom],
            mujoco.mjtGeom.mjGEOM_SPHERE,
            np.array([radius, 0, 0], dtype=np.float64),
            p.astype(np.float64),
            np.eye(3).flatten(),
            TRACE_RGBA,
        )
        scene.ngeom += 1


def render_frames(q: np.ndarray, width: int = 320, height: int = 240) -> np.ndarray:
    """Frames (T, height, K*width, 3) uint8 for K trajectories ``q`` (K, T, 7) tiled side by side."""
    import mujoco

    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 2:
        q = q[None]
    if q.ndim != 3 or q.shape[-1] != DOF:
        raise MotioncompError(f"render_frames expects joint trajectories (K, T, {DOF}), got {q.shape}")
    model = load_fr3(SCENE_ENTRY)
    data = mujoco.MjData(model)
    site = model.site("attachment_site").id
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as e:  # no GL context available
        gl = os.environ.get("MUJOCO_GL", "unset")
        raise MotioncompError(f"cannot create an offscreen renderer (MUJOCO_GL={gl}): {e}") from None
    K, T, _ = q.shape
    frames = np.zeros((T, height, K * width, 3), dtype=np.uint8)
    try:
        for k in range(K):
            trace = np.zeros((T, 3))
            for i in range(T):
                data.qpos[:DOF] = q[k, i]
                mujoco.mj_kinematics(model, data)
                trace[i] = data.site_xpos[site]
            # Look between the base and the mean end-effector position, so arm and path both fit.
            cam = _camera(lookat=np.array([0.6 * trace[:, 0].mean(), 0.6 * trace[:, 1].mean(), 0.4]))
            for i in range(T):
                data.qpos[:DOF] = q[k, i]
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=cam)
                # Shadows and reflections cost ~4x per frame in software GL and add nothing here.
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
                _add_trace(renderer.scene, trace[: i + 1])
                frames[i, :, k * width : (k + 1) * width] = renderer.render()
    finally:
        renderer.close()
    return frames


def write_video(path: Path, q: np.ndarray, fps: float = 20.0, width: int = 320, height: int = 240) -> Path:
    """Render trajectories ``q`` (K, T, 7) to an H.264 MP4 at ``path`` (written atomically)."""
    import imageio.v2 as iio

    frames = render_frames(q, width=width, height=height)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    with iio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8) as writer:
        for frame in frames:
            writer.append_data(frame)
    os.replace(tmp, path)
    return path
