"""Shared checks of a plan against the robot: waypoint errors and limits at 1 kHz."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def waypoint_errors(plan) -> tuple[float, float]:
    """Worst position [m] and orientation [rad] error over the reached waypoints, measured by
    FK here (not trusting the solver's own diagnostics). A rotation about a free tool axis is
    allowed: the orientation error is the rotation vector (target tool frame) less its free
    components."""
    robot, path, jp = plan.robot, plan.path, plan.joint_path
    data = robot.new_data()
    free = np.asarray(path.free_axes, bool)
    worst_p = worst_r = 0.0
    for i, ok in enumerate(jp.reached):
        if not ok:
            continue
        M = robot.tool_pose(jp.q[i], data)
        target = path.poses[i]
        worst_p = max(worst_p, float(np.linalg.norm(M.translation - target.translation)))
        err = pin.log3(target.rotation.T @ M.rotation)
        worst_r = max(worst_r, float(np.linalg.norm(err[~free])))
    return worst_p, worst_r


def limit_violation(plan, rate_hz: float = 1000.0) -> float:
    """Largest relative excess over any position, velocity or acceleration limit when the
    trajectory is resampled at ``rate_hz`` (0 when all hold)."""
    tr = plan.trajectory
    robot = plan.robot
    s = tr.sample(rate_hz)
    q = s.positions_nv()
    lo, hi = robot.angle_limits()
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    worst = 0.0
    finite = np.isfinite(lo)
    if finite.any():
        worst = max(worst, float(np.max((lo[finite] - q[:, finite]) / span[finite])))
        worst = max(worst, float(np.max((q[:, finite] - hi[finite]) / span[finite])))
    worst = max(worst, float(np.max(np.abs(s.qd) / robot.v_max - 1)))
    worst = max(worst, float(np.max(np.abs(s.qdd) / robot.a_max - 1)))
    return max(worst, 0.0)
