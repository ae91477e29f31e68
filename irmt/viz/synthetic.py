"""A synthetic "pull open drawer" plan for any arm, for the viewer's tests and benchmarks.

Not a planner: a damped least-squares IK through a straight pull (−x, 0.2 m) in front of the
robot, timed by a clamped cubic spline. It writes the ``irmt.plan/1`` keys a viewer reads, so
viewers can be tested before (and apart from) ``retarget.plan.pipeline``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

__all__ = ["synthetic_plan"]


def _ik(robot, q, target: pin.SE3, iters: int = 200) -> tuple[np.ndarray, float, float]:
    data = robot.new_data()
    lo, hi = robot.angle_limits()
    for _ in range(iters):
        pin.framesForwardKinematics(robot.model, data, q)
        cur = data.oMf[robot.tool_frame_id]
        err = pin.log6(cur.actInv(target)).vector
        if np.linalg.norm(err[:3]) < 1e-6 and np.linalg.norm(err[3:]) < 1e-5:
            break
        jac = pin.computeFrameJacobian(robot.model, data, q, robot.tool_frame_id, pin.LOCAL)
        dq = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
        q = pin.integrate(robot.model, q, 0.5 * dq)
        a = np.clip(robot.angles(q), lo + 1e-6, hi - 1e-6)
        q = robot.configuration(a)
    pin.framesForwardKinematics(robot.model, data, q)
    cur = data.oMf[robot.tool_frame_id]
    err = pin.log6(cur.actInv(target)).vector
    return (
        q,
        float(np.linalg.norm(cur.translation - target.translation)),
        float(np.linalg.norm(err[3:])),
    )


def _first_posture(robot, target: pin.SE3) -> np.ndarray:
    """The best IK solution for ``target`` from home, mid-range and 12 seeded random postures
    (stopping at the first exact one)."""
    rng = np.random.default_rng(0)
    seeds = [robot.q_home.copy(), robot.mid_configuration()]
    seeds += [robot.random_configuration(rng) for _ in range(12)]
    best = None
    for seed in seeds:
        got = _ik(robot, seed, target)
        if best is None or got[1] + got[2] < best[1] + best[2]:
            best = got
        if got[1] < 1e-5 and got[2] < 1e-4:
            break
    return best[0]


def _walk(robot, q: np.ndarray, rot: np.ndarray, pos: list) -> tuple[list, list[dict]]:
    """(joint angles, diagnostics) at each position of ``pos`` [m] with orientation ``rot``,
    each IK warm-started from the previous posture (from ``q`` first)."""
    qs, diags = [], []
    data = robot.new_data()
    for p in pos:
        q, perr, oerr = _ik(robot, q, pin.SE3(rot, p))
        qs.append(robot.angles(q))
        pin.computeJointJacobians(robot.model, data, q)
        jac = pin.getFrameJacobian(robot.model, data, robot.tool_frame_id, pin.LOCAL_WORLD_ALIGNED)
        manip = float(np.sqrt(max(np.linalg.det(jac @ jac.T), 0.0)))
        diags.append(
            {
                "reached": perr < 1e-3,
                "position_error": perr,
                "orientation_error": oerr,
                "manipulability": manip,
                "joint_margin": robot.limit_margin(q),
            }
        )
    return qs, diags


def _timed(robot, qa: np.ndarray) -> dict[str, list]:
    """The trajectory through the joint waypoints ``qa``: segments at 40 % of the velocity
    limits (0.15 s at least), a clamped cubic spline sampled at 50 Hz."""
    dist = np.abs(np.diff(qa, axis=0)) / (0.4 * robot.v_max)
    seg = np.maximum(dist.max(axis=1), 0.15)
    tk = np.r_[0.0, np.cumsum(seg)]
    spline = CubicSpline(tk, qa, axis=0, bc_type="clamped")
    t = np.linspace(0.0, tk[-1], max(int(tk[-1] * 50), 2) + 1)
    return {
        "t": t.tolist(),
        "q": spline(t).tolist(),
        "qd": spline(t, 1).tolist(),
        "qdd": spline(t, 2).tolist(),
    }


def synthetic_plan(
    robot,
    *,
    start: tuple[float, float, float] = (0.55, 0.0, 0.5),
    pull: float = 0.2,
    points: int = 16,
    fail_at: int | None = None,
) -> dict[str, Any]:
    """An ``irmt.plan/1`` dict for ``robot`` (a ``robots.Robot``): pregrasp 8 cm before the
    start point, grasp, then ``points`` waypoints pulling ``pull`` [m] towards the base (−x).
    The tool's approach axis points along +x. ``fail_at``: mark that waypoint as failed
    (out_of_reach) and stop the trajectory there."""
    start_p = np.asarray(start, float)
    x = np.array([1.0, 0.0, 0.0])
    # Tool frame: approach axis -> +x, closing axis -> +y (base), the third completes it.
    a_tool, c_tool = robot.approach_axis, robot.closing_axis
    tool_axes = np.stack([a_tool, c_tool, np.cross(a_tool, c_tool)], axis=1)
    base_axes = np.stack([x, [0.0, 1.0, 0.0], np.cross(x, [0.0, 1.0, 0.0])], axis=1)
    rot = base_axes @ tool_axes.T
    quat = pin.Quaternion(rot)
    quat_xyzw = [quat.x, quat.y, quat.z, quat.w]
    pos = [start_p - 0.08 * x] + [start_p - s * pull * x for s in np.linspace(0.0, 1.0, points)]
    labels = ["pregrasp", "grasp"] + ["motion"] * (points - 1)
    index = [-1, *np.linspace(0, 31, points).round().astype(int).tolist()]
    # A first posture from a few deterministic seeds; then warm starts along the pull.
    qs, diags = _walk(robot, _first_posture(robot, pin.SE3(rot, pos[0])), rot, pos)
    n_ok = len(pos) if fail_at is None else fail_at
    if fail_at is not None:
        for d in diags[fail_at:]:
            d["reached"] = False
    traj = _timed(robot, np.unwrap(np.array(qs[:n_ok]), axis=0))
    lo, hi = robot.angle_limits()

    def lim(a):
        return [None if not np.isfinite(v) else float(v) for v in a]

    failure = None
    if fail_at is not None:
        failure = {
            "waypoint": fail_at,
            "reason": "out_of_reach",
            "detail": f"waypoint {fail_at} is beyond the arm's reach (synthetic)",
        }
    return {
        "schema": "irmt.plan/1",
        "success": fail_at is None,
        "fraction": n_ok / len(pos),
        "failure": failure,
        "robot": robot.name,
        "urdf": robot.urdf_path,
        "package_dirs": list(robot.package_dirs),
        "tool_frame": robot.tool_frame,
        "joint_names": list(robot.joint_names),
        "command": {"action": "open", "object": "drawer", "motion": "pull open"},
        "points": points,
        "start_point": start_p.tolist(),
        "bearing": 0.0,
        "object": {
            "kind": "box",
            "position": (start_p + np.array([0.2, 0.0, -0.05])).tolist(),
            "size": [0.36, 0.45, 0.35],
            "yaw": 0.0,
        },
        "waypoints": [
            {"position": p.tolist(), "quaternion": quat_xyzw, "label": lab, "index": int(i)}
            for p, lab, i in zip(pos, labels, index, strict=True)
        ],
        "diagnostics": diags,
        "q_waypoints": [a.tolist() for a in qs[:n_ok]],
        "trajectory": traj,
        "limits": {
            "q_min": lim(lo),
            "q_max": lim(hi),
            "v_max": robot.v_max.tolist(),
            "a_max": robot.a_max.tolist(),
        },
        "prediction": None,
        "timing_ms": {"ik": 0.0, "toppra": 0.0, "total": 0.0},
        "options": {},
    }
