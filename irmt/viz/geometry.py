"""The scene's small geometry: 4x4 homogeneous transforms and the points a camera frames.

Transforms map a node's frame into its parent's (Meshcat's convention), positions in metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from irmt.viz.planio import Motion

__all__ = ["link_origins", "pose_matrix", "scaled", "translation"]


def pose_matrix(position: Sequence[float], quaternion_xyzw: Sequence[float] | None) -> np.ndarray:
    """The transform at ``position`` [m] turned by the quaternion (x, y, z, w; normalized;
    None: no rotation)."""
    m = np.eye(4)
    m[:3, 3] = np.asarray(position, float)
    if quaternion_xyzw is not None:
        x, y, z, w = (float(v) for v in quaternion_xyzw)
        m[:3, :3] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    return m


def translation(p: Sequence[float]) -> np.ndarray:
    """The transform moving by ``p`` [m]."""
    m = np.eye(4)
    m[:3, 3] = np.asarray(p, float)
    return m


def scaled(m: np.ndarray, s: float) -> np.ndarray:
    """``m`` with its rotation block scaled by ``s`` (a uniformly scaled node)."""
    out = m.copy()
    out[:3, :3] *= s
    return out


def link_origins(robot: Any, motion: Motion | None, q0: np.ndarray) -> np.ndarray:
    """(K, 3) [m, base frame]: every joint frame's origin and the tool frame's, at ``q0`` (no
    motion) or at every fifth sample of ``motion`` (the points a camera must frame)."""
    data = robot.new_data()
    configs = [q0] if motion is None else [robot.configuration(a) for a in motion.angles[::5]]
    pts = []
    for q in configs:
        pin.framesForwardKinematics(robot.model, data, q)
        pts.extend(d.translation.copy() for d in data.oMi)
        pts.append(data.oMf[robot.tool_frame_id].translation.copy())
    return np.array(pts)
