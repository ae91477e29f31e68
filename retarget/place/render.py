"""The built-in scene's images: an object's front face, the table top and a wall behind,
rendered exactly for a camera (depth: z in the camera frame [m]; colour: shaded planes).

Frames: the robot base frame [m] (z up, the table top at z = 0); the camera pose maps camera
(OpenCV) points into it.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from predictor.camera.intrinsics import Intrinsics

__all__ = ["render_front_face"]


def render_front_face(
    cam: Intrinsics,
    pose: pin.SE3,
    eye: np.ndarray,
    distance: float,
    height: float,
    forward: np.ndarray,
    lateral: np.ndarray,
    face_size: tuple[float, float],
    wall_behind: float,
) -> tuple[np.ndarray, np.ndarray, tuple[float, float, float, float] | None]:
    """(depth (H, W) [m], image (H, W, 3) uint8, object_box or None) seen by ``cam`` at
    ``pose`` (its origin ``eye`` [m]).

    The vertical face stands ``distance`` [m] along ``forward`` (unit, horizontal), spanning
    ``face_size`` = (width along ``lateral``, height) [m] around the point ``height`` [m] up
    (down to the table when that is lower); the table is ``z = 0``, the wall ``wall_behind``
    [m] behind the face; rays hitting none read 0. The box is the face's bounding box in the
    image (edge coordinates), None when it is not in front of the camera."""
    # One ray per pixel, with camera-z = 1 so that a hit at ray parameter t has depth t.
    vv, uu = np.mgrid[0 : cam.height, 0 : cam.width]
    pixels = np.column_stack([uu.ravel(), vv.ravel()]).astype(float)
    rays = np.column_stack([cam.undistort_normalised(pixels), np.ones(len(pixels))])
    dirs = rays @ pose.rotation.T
    half_w = face_size[0] / 2.0
    z_lo = min(0.0, height - face_size[1] / 2.0)
    z_hi = height + face_size[1] / 2.0
    with np.errstate(divide="ignore", invalid="ignore"):
        along = dirs @ forward
        t_face = (distance - eye @ forward) / along
        hit = eye + t_face[:, None] * dirs
        on_face = (
            (t_face > 0)
            & (np.abs(hit @ lateral) <= half_w)
            & (hit[:, 2] >= z_lo)
            & (hit[:, 2] <= z_hi)
        )
        t_table = np.where(dirs[:, 2] < 0, -eye[2] / dirs[:, 2], np.inf)
        t_wall = (distance + wall_behind - eye @ forward) / along
    t_face = np.where(on_face, t_face, np.inf)
    t_wall = np.where(t_wall > 0, t_wall, np.inf)
    stack = np.column_stack([t_face, t_table, t_wall])
    which = np.argmin(stack, axis=1)
    t = stack[np.arange(len(stack)), which]
    depth = np.where(np.isfinite(t), t, 0.0).reshape(cam.shape)
    colours = np.array([[150, 150, 160], [170, 120, 80], [230, 230, 225]], dtype=float)
    shade = np.clip(1.15 - 0.08 * depth.ravel(), 0.6, 1.0)
    rgb = colours[which] * shade[:, None]
    rgb[~np.isfinite(t)] = 0.0
    image = np.clip(rgb, 0, 255).astype(np.uint8).reshape(*cam.shape, 3)

    corners = [
        distance * forward + sl * half_w * lateral + np.array([0.0, 0.0, z])
        for sl in (-1.0, 1.0)
        for z in (z_lo, z_hi)
    ]
    in_cam = [pose.actInv(p) for p in corners]
    box = None
    if all(p[2] > 0 for p in in_cam):
        uv = cam.project(np.array(in_cam)) + 0.5  # pixel centres → edge coordinates
        x1, y1 = np.clip(uv.min(axis=0), 0, [cam.width, cam.height])
        x2, y2 = np.clip(uv.max(axis=0), 0, [cam.width, cam.height])
        if x2 > x1 and y2 > y1:
            box = (float(x1), float(y1), float(x2), float(y2))
    return depth, image, box
