"""The arm's reach, one definition for every user (``irmt robots``, the planner's
out-of-reach verdict): an upper bound from the kinematic tree alone."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["REACH_DEFINITION", "reach_bound"]

#: How the reach is defined, for messages and table headings.
REACH_DEFINITION = "from the first joint, every link straight"


def reach_bound(robot) -> tuple[np.ndarray, float]:
    """The first joint's origin in the base frame [m] and an upper bound [m] on the distance
    from it to the tool frame's origin over every configuration: the joint-to-joint offsets
    (plus the stroke of prismatic joints) and the tool offset, all laid straight. A target
    farther than this from the first joint is out of reach for certain."""
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    shoulder = data.oMi[1].translation.copy() if model.njoints > 1 else np.zeros(3)
    fid = int(robot.tool_frame_id)
    frame = model.frames[fid]
    total = float(np.linalg.norm(frame.placement.translation))
    j = int(frame.parentJoint)
    q_lo, q_hi = np.asarray(robot.q_min, float), np.asarray(robot.q_max, float)
    while j >= 1:
        if j > 1:
            total += float(np.linalg.norm(model.jointPlacements[j].translation))
        kind = model.joints[j].shortname()
        if kind.startswith("JointModelP") and not kind.startswith("JointModelPlanar"):
            i = model.joints[j].idx_q  # a prismatic joint adds its stroke
            total += max(abs(q_lo[i]), abs(q_hi[i]))
        j = int(model.parents[j])
    return shoulder, total
