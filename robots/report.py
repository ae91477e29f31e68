"""A plain description of a :class:`Robot` (for ``irmt robots inspect`` and other tools)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robots.reach import reach_bound
from robots.robot import Robot

__all__ = ["describe", "tool_frame_candidates"]


def _num(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def tool_frame_candidates(robot: Robot) -> list[str]:
    """The links that move with the arm's last joint (the tool frame's joint): the frames a
    ``tool_frame`` can name without changing the arm."""
    last = robot.model.frames[robot.tool_frame_id].parentJoint
    return [
        f.name for f in robot.model.frames if f.type == pin.FrameType.BODY and f.parentJoint == last
    ]


def describe(robot: Robot, reach_samples: int = 1000) -> dict:
    """A JSON-ready dict: chain, joints with type and limits, tool frame, axes, notes, warnings.

    Units: positions [rad or m], velocities [rad/s or m/s], accelerations [rad/s² or m/s²],
    reach bound [m] (:func:`robots.reach.reach_bound`, the planner's out-of-reach test).
    ``null`` marks an absent limit (continuous joints).
    """
    lo, hi = robot.angle_limits()
    joints = []
    for i, name in enumerate(robot.joint_names):
        joints.append(
            {
                "name": name,
                "type": robot.joint_types[i],
                "lower": _num(lo[i]),
                "upper": _num(hi[i]),
                "velocity": float(robot.v_max[i]),
                "acceleration": float(robot.a_max[i]),
                "home": float(robot.angles(robot.q_home)[i]),
            }
        )
    return {
        "name": robot.name,
        "description": robot.description,
        "urdf": robot.urdf_path,
        "root_link": robot.root_link,
        "dof": robot.dof,
        "nq": robot.nq,
        "tool_frame": robot.tool_frame,
        "approach_axis": robot.approach_axis.tolist(),
        "closing_axis": robot.closing_axis.tolist(),
        "reach_bound": round(reach_bound(robot)[1], 4),  # [m] REACH_DEFINITION
        "joints": joints,
        "locked": {k: float(v) for k, v in robot.locked.items()},
        "collision_pairs": (
            len(robot.collision_model.collisionPairs) if robot.collision_model is not None else 0
        ),
        "has_visuals": robot.visual_model is not None,
        "tool_frame_candidates": tool_frame_candidates(robot),
        "frames": [f.name for f in robot.model.frames if f.type == pin.FrameType.BODY],
        "notes": list(robot.notes),
        "warnings": list(robot.warnings),
    }
