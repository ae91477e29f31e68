"""The approach along the tool's settled approach axis: where the grasp preset leaves a
rotation free, the pregrasp is moved onto the axis the IK settled the hand on and the path
solved again.

Frames: poses in the robot base frame [m]; the approach axis in the tool frame.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace

import numpy as np
import pinocchio as pin

from retarget.ik import IkOptions, JointPath, solve_path
from retarget.path.waypoints import CartesianPath
from robots import Robot

__all__ = ["APPROACH_ALIGNMENT", "approach_along_tool"]

log = logging.getLogger(__name__)

#: [rad] Largest angle between the tool's settled approach axis at the grasp and the
#: pregrasp → grasp direction before the pregrasp is moved onto that axis (2°).
APPROACH_ALIGNMENT = math.radians(2.0)
#: Re-solves at most, each from the last settled turn.
_APPROACH_PASSES = 3


def approach_along_tool(
    robot: Robot,
    path: CartesianPath,
    joint_path: JointPath,
    ik_options: IkOptions,
    rng: np.random.Generator | None,
    depth: float = 0.0,
) -> tuple[CartesianPath, JointPath]:
    """The approach along the tool's *settled* approach axis when the preset leaves a
    rotation free.

    The pregrasp sits back from the grasp along the preset's nominal approach. With a free
    axis that turns the approach axis (a cup's "normal": yaw about the vertical), the IK may
    settle the hand at the grasp turned away from that direction (Panda: 58°), and the
    pregrasp → grasp segment then runs sideways across the tool: open fingers sweep into the
    object instead of closing in around it. Here, when the settled approach axis at the grasp
    is more than :data:`APPROACH_ALIGNMENT` off the segment, the pregrasp is moved the same
    distance back along that axis (at the settled grasp orientation) and the path solved
    again from the grasp configuration; the new solution is kept when it reaches at least
    as far, else the first one is. A tool point ``depth`` [m] past the grasp feature
    (:func:`retarget.path.tool.grasp_depth`) is kept that far along the settled axis (every
    pose moved by ``depth`` × the change of the axis). Paths without a free axis, a pregrasp
    or a reached grasp are returned as they are.
    """
    labels = path.labels
    if (
        not bool(np.any(path.free_axes))
        or len(labels) < 2
        or labels[0] != "pregrasp"
        or labels[1] != "grasp"
    ):
        return path, joint_path
    p_grasp = np.asarray(path.poses[1].translation, float)
    dist = float(np.linalg.norm(p_grasp - path.poses[0].translation))
    applied = np.asarray(path.poses[1].rotation, float) @ np.asarray(robot.approach_axis, float)
    applied /= np.linalg.norm(applied)  # the axis the depth is currently applied along
    first = None
    for _ in range(_APPROACH_PASSES):  # the re-solve may settle a slightly different turn
        if dist <= 0.0 or not bool(joint_path.reached[1]):
            break
        settled = np.asarray(joint_path.tool_poses[1].rotation, float)
        axis = settled @ np.asarray(robot.approach_axis, float)
        axis /= np.linalg.norm(axis)
        off = p_grasp - np.asarray(path.poses[0].translation, float)
        angle = math.acos(float(np.clip(axis @ off / dist, -1.0, 1.0)))
        first = angle if first is None else first
        if angle <= APPROACH_ALIGNMENT:
            break
        shift = depth * (axis - applied)
        poses = [pin.SE3(T.rotation, T.translation + shift) for T in path.poses[1:]]
        grasp_at = poses[0].translation.copy()
        moved = replace(path, poses=(pin.SE3(settled, grasp_at - dist * axis), *poses))
        again = solve_path(robot, moved, ik_options, rng=rng, q_start=joint_path.q[1])
        if not (again.success or again.fraction > joint_path.fraction):
            break
        path, joint_path, p_grasp, applied = moved, again, grasp_at, axis
    if first is not None and first > APPROACH_ALIGNMENT:
        log.info(
            "approach along the tool's settled approach axis (it was %.1f° off the preset's)",
            math.degrees(first),
        )
    return path, joint_path
