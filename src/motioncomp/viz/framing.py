"""A camera that frames what moves: the arm's links and the end-effector paths, nothing else.

:func:`view_angles` picks the viewing direction from the paths (look across the main horizontal
direction of motion, from the front of the robot, a little obliquely; look down more when the
motion is flat), and :func:`fit_camera` picks the look-at point and distance so that every given
point (the arm's bodies over all frames, the paths, the base) lands inside the image with a margin.
MuJoCo's free camera looks along ``(cos az cos el, sin az cos el, sin el)`` from
``lookat - distance * forward``; angles are in degrees.
"""

from __future__ import annotations

import numpy as np

DEFAULT_AZIMUTH = 150.0  # from the front right of the robot (which faces +x)
OBLIQUE_DEG = 30.0  # turn the side view this far toward the front
MIN_MOTION_M = 0.01  # below this spread of motion the default azimuth is used


def _basis(azimuth: float, elevation: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    az, el = np.radians(azimuth), np.radians(elevation)
    forward = np.array([np.cos(az) * np.cos(el), np.sin(az) * np.cos(el), np.sin(el)])
    up = np.array([-np.cos(az) * np.sin(el), -np.sin(az) * np.sin(el), np.cos(el)])
    return forward, up, np.cross(forward, up)


def view_angles(paths: np.ndarray) -> tuple[float, float]:
    """Azimuth and elevation (degrees) to watch end-effector ``paths`` (K, T, 3) move.

    The camera sits to the side of the main horizontal direction of motion (so that motion
    crosses the image), on the robot's front side, turned ``OBLIQUE_DEG`` toward the front;
    the elevation goes from -15° (mostly vertical motion) to -40° (flat motion).
    """
    d = (paths - paths[:, :1]).reshape(-1, 3)
    horizontal, vertical = float(np.linalg.norm(d[:, :2].std(0))), float(d[:, 2].std())
    elevation = -(15.0 + 25.0 * horizontal / max(horizontal + vertical, 1e-9))
    if max(horizontal, vertical) < MIN_MOTION_M or horizontal < 0.25 * vertical:
        return DEFAULT_AZIMUTH, elevation
    w, v = np.linalg.eigh(np.cov(d[:, :2].T))
    axis = v[:, np.argmax(w)]
    side = np.array([-axis[1], axis[0]])  # where the camera sits, seen from the look-at point
    if abs(side[0]) < 0.1:
        side = side if side[1] < 0 else -side  # motion along x: watch from -y
    elif side[0] < 0:
        side = -side  # from the front
    turns = [np.radians(a) for a in (OBLIQUE_DEG, -OBLIQUE_DEG)]
    rotated = [np.array([np.cos(t) * side[0] - np.sin(t) * side[1], np.sin(t) * side[0] + np.cos(t) * side[1]])
               for t in turns]
    side = max(rotated, key=lambda s: s[0])
    return float(np.degrees(np.arctan2(-side[1], -side[0]))), elevation


def fit_camera(points: np.ndarray, azimuth: float, elevation: float, aspect: float, fovy: float = 45.0,
               pad: float = 0.06, fill: float = 0.96, rounds: int = 4) -> tuple[np.ndarray, float]:
    """Look-at point and distance that fit ``points`` (N, 3) with ``pad`` metres around them.

    ``aspect`` is width / height, ``fovy`` the vertical field of view (degrees), ``fill`` the
    fraction of the image the points may use. Each round takes the smallest distance that keeps
    every point inside, then shifts the look-at point sideways to centre the points' perspective
    image (near points look bigger, so centring their 3-D extent is not enough).
    """
    forward, up, right = _basis(azimuth, elevation)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    ty = np.tan(np.radians(fovy) / 2) * fill
    tx = ty * aspect
    lookat = (p.min(0) + p.max(0)) / 2
    for _ in range(rounds):
        rel = p - lookat
        need_y = (np.abs(rel @ up) + pad) / ty - rel @ forward
        need_x = (np.abs(rel @ right) + pad) / tx - rel @ forward
        dist = float(max(need_y.max(), need_x.max(), 0.3))
        depth = dist + rel @ forward
        y, x = (rel @ up) / depth, (rel @ right) / depth
        lookat = lookat + up * dist * (y.max() + y.min()) / 2 + right * dist * (x.max() + x.min()) / 2
    rel = p - lookat
    need_y = (np.abs(rel @ up) + pad) / ty - rel @ forward
    need_x = (np.abs(rel @ right) + pad) / tx - rel @ forward
    return lookat, float(max(need_y.max(), need_x.max(), 0.3))


def make_camera(lookat: np.ndarray, distance: float, azimuth: float, elevation: float):
    """A MuJoCo free camera (``mujoco.MjvCamera``) with these settings."""
    import mujoco

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    return cam
