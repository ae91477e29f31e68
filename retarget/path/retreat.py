"""The retreat after the release: the tool backed away from the released part, its
orientation kept, along the first direction the IK can track without a contact.

Frames: positions in the robot base frame [m]; the approach axis in the tool frame.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from retarget.ik import IkOptions
from retarget.ik.path import solver_for
from robots import Robot

__all__ = ["retreat_path"]


def retreat_path(
    robot: Robot,
    q_end: np.ndarray,
    distance: float,
    ik_options=None,
    world=None,
    state=None,
) -> tuple[np.ndarray, str] | None:
    """Joint path (N, nq) moving the tool up to ``distance`` [m] away from the released part,
    its orientation kept, and which way and how far.

    Directions, in order of preference: back along the tool's approach axis, straight up,
    back and up, down (a bar's fingers slide off along it). Each is tracked from ``q_end``
    by the IK (its options: limit margins, tolerances) through the quarter, half,
    three-quarter and full distance, stopping at the first point it cannot reach, that
    jumps (``max_joint_jump``) or that puts the arm in self-collision; with ``world`` (and the
    world ``state`` the interaction left), a motion touching the world is cut before the
    contact. The motion returned is the straight joint-space segment from ``q_end`` to the
    last point reached when that segment touches nothing (two rows, timed in closed form;
    the tool strays a few millimetres from the IK's straight line), else the IK's points.
    The first direction that reaches the full distance is taken, else the one that
    got farthest (2 cm or more). None when no direction gets that far."""
    o = ik_options or IkOptions()
    solver = solver_for(robot, o)
    ik, checker = solver.ik, solver.checker
    model = robot.model
    q_end = np.asarray(q_end, float)
    T = robot.tool_pose(q_end)
    back = -(T.rotation @ np.asarray(robot.approach_axis, float))
    up = np.array([0.0, 0.0, 1.0])
    diag = back + up
    diag = diag / (np.linalg.norm(diag) or 1.0)
    ways = (("back along the approach", back), ("up", up), ("back and up", diag), ("down", -up))
    fractions = (0.25, 0.5, 0.75, 1.0)
    best = None
    self_check = checker is not None and checker.available
    ik.set_free_axes(None)  # the whole orientation kept, every direction
    for label, direction in ways:
        # From q_end only: a retreat on another IK branch would be a new motion, not a retreat.
        ik.reset(q_end)
        rows = [q_end]
        for f in fractions:
            target = pin.SE3(T.rotation, T.translation + f * distance * direction)
            if not ik.converge(target, o.tol_position, o.tol_orientation, o.max_iterations):
                break
            q = np.array(ik.q, float)
            if np.abs(pin.difference(model, rows[-1], q)).max() > o.max_joint_jump:
                break
            if self_check and checker.in_collision(q):  # no point tracking past it
                break
            rows.append(q)
        R = np.array(rows)
        if len(R) > 2 and (world is None or world.first_collision(R[[0, -1]], state) is None):
            # The straight joint-space segment to the last point reached, when it touches
            # nothing: timed in closed form (the tool within a few mm of the IK's line).
            k = len(R) - 1
            R = R[[0, -1]]
        else:
            if world is not None and len(R) > 1:
                hit = world.first_collision(R, state)
                R = R if hit is None else R[: hit.row + 1]
            k = len(R) - 1  # retreat points reached in order
        if k < 1 or fractions[k - 1] * distance < 0.02 - 1e-12:
            continue
        found = (R, f"{label}, {fractions[k - 1] * distance:.3f} m")
        if k == len(fractions):
            return found
        if best is None or k > best[0]:
            best = (k, found)
    return None if best is None else best[1]
