"""Camera poses: checked rigid transforms, their JSON form, and a look-at pose.

A pose is a ``pinocchio.SE3`` mapping points of a child frame (the camera's, OpenCV: x right,
y down, z forward) into its parent frame [m]: ``p_parent = R p_child + t``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from retarget.errors import InvalidCameraPoseError, SceneFileError

__all__ = ["as_se3", "look_at", "pose_from_json", "pose_to_json"]

_ROTATION_TOLERANCE = 1e-6


def _check_rotation(rotation: np.ndarray, what: str) -> None:
    r = np.asarray(rotation, dtype=float)
    if r.shape != (3, 3) or not np.isfinite(r).all():
        raise InvalidCameraPoseError(
            f"{what}: the rotation must be a finite 3×3 matrix, got {r.shape}."
        )
    ortho = float(np.abs(r.T @ r - np.eye(3)).max())
    det = float(np.linalg.det(r))
    if ortho > _ROTATION_TOLERANCE or abs(det - 1.0) > _ROTATION_TOLERANCE:
        raise InvalidCameraPoseError(
            f"{what}: the rotation is not a rotation (|RᵀR − I|max = {ortho:.3g}, det = {det:.6g}; "
            f"both must be within {_ROTATION_TOLERANCE} of I and +1). A scaled or mirrored matrix "
            "does not describe a camera pose; re-orthonormalise it (e.g. pinocchio's "
            "`pin.Quaternion(R).normalized().matrix()`) or fix its source."
        )


def as_se3(pose: Any, what: str) -> pin.SE3:
    if isinstance(pose, pin.SE3):
        rotation, translation = np.array(pose.rotation), np.array(pose.translation)
    else:
        m = np.asarray(pose, dtype=float)
        if m.shape != (4, 4):
            raise InvalidCameraPoseError(
                f"{what} must be a pinocchio.SE3 or a 4×4 homogeneous matrix, got {type(pose)}."
            )
        if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise InvalidCameraPoseError(
                f"{what}: the last row of the 4×4 matrix is not (0 0 0 1)."
            )
        rotation, translation = m[:3, :3].copy(), m[:3, 3].copy()
    _check_rotation(rotation, what)
    if not np.isfinite(translation).all():
        raise InvalidCameraPoseError(
            f"{what}: the translation {translation.tolist()} is not finite."
        )
    return pin.SE3(rotation, translation)


def pose_to_json(pose: pin.SE3) -> dict[str, list[float]]:
    xyzquat = pin.SE3ToXYZQUAT(pose)
    return {
        "position": [float(v) for v in xyzquat[:3]],
        "quaternion": [float(v) for v in xyzquat[3:]],
    }


def pose_from_json(data: Any, what: str) -> pin.SE3:
    if not isinstance(data, Mapping):
        raise SceneFileError(f"{what} must be an object with position and quaternion (x, y, z, w).")
    if "matrix" in data:
        return as_se3(np.asarray(data["matrix"], dtype=float), what)
    try:
        position = np.asarray(data["position"], dtype=float)
        quat = np.asarray(data["quaternion"], dtype=float)
    except KeyError as exc:
        raise SceneFileError(
            f"{what} lacks {exc.args[0]!r}; give position [x, y, z] [m] and quaternion "
            "[x, y, z, w], or a 4×4 matrix."
        ) from exc
    if position.shape != (3,) or quat.shape != (4,):
        raise SceneFileError(f"{what}: position must have 3 values and quaternion 4 (x, y, z, w).")
    norm = float(np.linalg.norm(quat))
    if not math.isfinite(norm) or abs(norm - 1.0) > 1e-6:
        raise InvalidCameraPoseError(
            f"{what}: quaternion {quat.tolist()} has norm {norm:.9g}, so it is not a rotation; "
            "write a unit quaternion (x, y, z, w)."
        )
    return as_se3(pin.XYZQUATToSE3(np.concatenate([position, quat])), what)


def look_at(eye: Any, target: Any, up: Any = (0.0, 0.0, 1.0)) -> pin.SE3:
    """The pose of a camera at ``eye`` [m] whose optical axis passes through ``target`` [m].

    Both in the same (base) frame; the image's "up" (−y of the camera) leans towards ``up``.
    """
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    z = target - eye
    if np.linalg.norm(z) < 1e-9:
        raise InvalidCameraPoseError("look_at: eye and target coincide.")
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise InvalidCameraPoseError(
            "look_at: the optical axis is parallel to `up`; pick another up."
        )
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return pin.SE3(np.column_stack([x, y, z]), eye)
