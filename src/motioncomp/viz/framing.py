"""A camera that frames what moves: the arm's links and the end-effector paths, nothing else.

:func:`view_angles` picks the viewing direction from the paths (from the robot's front side, at
the angle where every tile's motion spreads most across the image; looking down more when the
motion is flat), and :func:`fit_camera` picks the look-at point and distance so that every given
point (the arm's bodies over all frames, the paths, the base) lands inside the image with a margin.
MuJoCo's free camera looks along ``(cos az cos el, sin az cos el, sin el)`` from
``lookat - distance * forward``; angles are in degrees.
"""

from __future__ import annotations

import numpy as np

DEFAULT_AZIMUTH = 150.0  # from the front right of the robot (which faces +x)
MAX_SIDE_DEG = 60.0  # how far the camera may turn from straight in front of the robot
OBLIQUE_DEG = 30.0  # the preferred turn when views are otherwise equal
MIN_MOTION_M = 0.01  # below this spread of motion the default azimuth is used
ELEVATION = (10.0, 28.0)  # degrees below the horizon for vertical and for flat motion (from higher up, the
# forearm hides the flange's path beneath it)


def _basis(azimuth: float, elevation: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    az, el = np.radians(azimuth), np.radians(elevation)
    forward = np.array([np.cos(az) * np.cos(el), np.sin(az) * np.cos(el), np.sin(el)])
    up = np.array([-np.cos(az) * np.sin(el), -np.sin(az) * np.sin(el), np.cos(el)])
    return forward, up, np.cross(forward, up)


def view_angles(paths: np.ndarray) -> tuple[float, float]:
    """Azimuth and elevation (degrees) to watch end-effector ``paths`` (K, T, 3) move.

    The elevation goes from -10° (mostly vertical motion) to -28° (flat motion). The camera
    stays on the robot's front side, within ``MAX_SIDE_DEG`` of straight ahead (from behind or
    straight from the side the arm hides the end effector), at the angle where the path that is
    seen worst is seen best: the largest smallest spread of the tiles' motions across the image.
    Ties go to the view nearest ``OBLIQUE_DEG`` to the side, from -y first.
    """
    d = paths - paths[:, :1]
    horizontal = float(np.linalg.norm(d[..., :2].reshape(-1, 2).std(0)))
    vertical = float(d[..., 2].std())
    elevation = -(ELEVATION[0] + (ELEVATION[1] - ELEVATION[0]) * horizontal / max(horizontal + vertical, 1e-9))
    if max(horizontal, vertical) < MIN_MOTION_M:
        return DEFAULT_AZIMUTH, elevation
    covs = [np.cov(tile.T) for tile in d]  # each tile's 3x3 covariance of its motion
    best, best_score = DEFAULT_AZIMUTH, -np.inf
    for side in np.arange(-MAX_SIDE_DEG, MAX_SIDE_DEG + 1e-9, 5.0):  # camera direction from the look-at point
        azimuth = 180.0 + side  # looking back toward the robot
        _, up, right = _basis(azimuth, elevation)
        seen = min(float(up @ c @ up + right @ c @ right) for c in covs)
        score = round(seen, 8) - 1e-9 * abs(abs(side) - OBLIQUE_DEG)
        if score > best_score:
            best, best_score = azimuth, score
    return float(best), elevation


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
