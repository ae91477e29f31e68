"""The camera's pose in the robot base frame, as a 4×4 homogeneous matrix.

A pose is given as a ``pinocchio.SE3``, a 4×4 array, or a JSON object: ``position`` [x, y, z]
[m] with ``quaternion`` [x, y, z, w], or ``matrix`` (4×4). The rotation is checked to be one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from predictor.errors import RecordingError

__all__ = ["as_pose_matrix"]


def as_pose_matrix(pose: Any, what: str = "camera_pose") -> np.ndarray:
    """A 4×4 homogeneous matrix (new array) from a ``pinocchio.SE3``, a 4×4 array or a JSON dict
    (``position`` + ``quaternion`` (x, y, z, w), or ``matrix``); the rotation is checked."""
    try:
        return _rigid_matrix(pose, what)
    except (TypeError, ValueError) as exc:  # text, None or ragged lists where numbers belong
        raise RecordingError(
            f"{what}: not numbers ({exc}); give position [x, y, z] [m] and quaternion "
            "[x, y, z, w], or a 4×4 matrix"
        ) from exc


def _rigid_matrix(pose: Any, what: str) -> np.ndarray:
    if isinstance(pose, Mapping):
        if "matrix" in pose:
            m = np.asarray(pose["matrix"], dtype=float)
        else:
            try:
                p = np.asarray(pose["position"], dtype=float).reshape(3)
                q = np.asarray(pose["quaternion"], dtype=float).reshape(4)
            except (KeyError, ValueError) as exc:
                raise RecordingError(
                    f"{what}: give position [x, y, z] [m] and quaternion [x, y, z, w], or a 4×4 "
                    "matrix"
                ) from exc
            norm = float(np.linalg.norm(q))
            if not math.isfinite(norm) or abs(norm - 1.0) > 1e-6:
                raise RecordingError(
                    f"{what}: quaternion {q.tolist()} has norm {norm:.9g}; write a unit "
                    "quaternion (x, y, z, w)"
                )
            x, y, z, w = q
            rot = np.array(
                [
                    [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
                ]
            )
            m = np.eye(4)
            m[:3, :3] = rot
            m[:3, 3] = p
    elif hasattr(pose, "homogeneous"):
        m = np.array(pose.homogeneous, dtype=float)
    else:
        m = np.array(pose, dtype=float)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise RecordingError(
            f"{what} must be a 4×4 finite matrix or a pinocchio.SE3, got {m.shape}"
        )
    r = m[:3, :3]
    ortho = float(np.abs(r.T @ r - np.eye(3)).max())
    det = float(np.linalg.det(r))
    if ortho > 1e-6 or abs(det - 1.0) > 1e-6 or not np.allclose(m[3], [0, 0, 0, 1]):
        raise RecordingError(
            f"{what} is not a rigid transform (|RᵀR − I|max = {ortho:.3g}, det = {det:.6g}); "
            "give the camera frame's pose in the robot base frame"
        )
    return m
