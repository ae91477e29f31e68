"""An independent check of a written plan (``plan.json``), trusting none of the planner's own
diagnostics: a fresh Pinocchio model built from the URDF the plan names, forward kinematics of
its samples, every waypoint met in order, limits at every sample, ``qd`` consistent with ``q``,
the tool within the plan's path tolerance of the polyline through its waypoints at 1 kHz, and
every joint the plan's default margin from its URDF limits.

Used by ``tests/retarget/plan/test_random_plans.py`` and ``benchmarks/property_plans.py``.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from itertools import pairwise
from typing import Any

import numpy as np
import pinocchio as pin

POSITION_TOL = 2e-3  # [m] a waypoint is met when a sample of the dense motion is this near
ORIENTATION_TOL = np.radians(3.0)  # [rad] ... and its tool orientation this near
SUB_STEPS = 8  # cubic Hermite points between two output samples, for the waypoint search
RATE_HZ = 1000.0  # the path-tolerance check's sampling rate
#: [m] Added to the plan's tolerance: a cubic Hermite through the file's samples (100 Hz) is
#: not the timed trajectory itself (piecewise quadratic), off by ~a_max dt^2 / 8 x the lever.
HERMITE_SLACK = 1e-4


@lru_cache(maxsize=16)
def _fresh_model(urdf: str, package_dirs: tuple[str, ...]) -> pin.Model:
    return pin.buildModelFromUrdf(urdf)


def _full_configuration(model: pin.Model, names: list[str], q_arm: np.ndarray) -> np.ndarray:
    """The full model's q with the arm joints set from their angles (continuous joints as
    cos/sin) and every other joint at neutral."""
    q = pin.neutral(model)
    for name, value in zip(names, q_arm, strict=True):
        jid = model.getJointId(name)
        joint = model.joints[jid]
        if joint.nq == 2:  # continuous (revolute unbounded): cos, sin
            q[joint.idx_q : joint.idx_q + 2] = (np.cos(value), np.sin(value))
        else:
            q[joint.idx_q] = value
    return q


def _frame_id(model: pin.Model, name: str) -> int:
    """The frame named ``name``: an operational or body frame first (a fixed joint may share
    the name of its child link; both sit at the same placement)."""
    ids = [i for i, f in enumerate(model.frames) if f.name == name]
    if not ids:
        raise KeyError(f"no frame {name!r} in the URDF")
    rank = {pin.FrameType.OP_FRAME: 0, pin.FrameType.BODY: 1, pin.FrameType.FIXED_JOINT: 2}
    return min(ids, key=lambda i: rank.get(model.frames[i].type, 3))


def tool_poses(plan: Mapping[str, Any], q_rows: np.ndarray) -> list[pin.SE3]:
    """FK of the plan's tool frame for each arm configuration row, on a fresh model."""
    model = _fresh_model(plan["urdf"], tuple(plan.get("package_dirs") or ()))
    data = model.createData()
    fid = _frame_id(model, plan["tool_frame"])
    out = []
    for row in q_rows:
        pin.framesForwardKinematics(
            model, data, _full_configuration(model, plan["joint_names"], row)
        )
        out.append(pin.SE3(data.oMf[fid]))
    return out


def _hermite_at(t: np.ndarray, q: np.ndarray, qd: np.ndarray, T: np.ndarray) -> np.ndarray:
    """The cubic Hermite through the samples (t, q, qd), at the times ``T``."""
    i = np.clip(np.searchsorted(t, T, side="right") - 1, 0, len(t) - 2)
    h = (t[i + 1] - t[i])[:, None]
    s = (T - t[i])[:, None] / h
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * q[i] + h10 * h * qd[i] + h01 * q[i + 1] + h11 * h * qd[i + 1]


def _dense(t: np.ndarray, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Cubic Hermite points between the samples (the samples themselves included)."""
    s = np.linspace(0.0, 1.0, SUB_STEPS, endpoint=False)
    T = (t[:-1, None] + s[None, :] * np.diff(t)[:, None]).ravel()
    return np.vstack([_hermite_at(t, q, qd, T), q[-1:]])


def _polyline_distance(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(n,) [m] each point's distance to the polyline through ``corners`` (m, 3)."""
    best = np.full(len(points), np.inf)
    for a, b in pairwise(corners):
        ab = b - a
        L = float(ab @ ab)
        u = np.clip((points - a) @ ab / L, 0.0, 1.0) if L > 0 else np.zeros(len(points))
        best = np.minimum(best, np.linalg.norm(points - (a + u[:, None] * ab), axis=1))
    return best


def _on_path_window(plan: Mapping[str, Any], t: np.ndarray) -> tuple[float, float]:
    """[s] The stretch of a plan that follows its waypoints: from the first phase after the
    transit to the end of the interaction; the whole trajectory when it has no phases."""
    phases = plan.get("phases") or []
    if not phases:
        return float(t[0]), float(t[-1])
    after = [p for p in phases if p["name"] != "transit"]
    inter = [p for p in phases if p["name"] == "interaction"]
    return float(after[0]["t_start"]), float((inter or after)[-1]["t_end"])


def path_problems(plan: Mapping[str, Any], q_lo: np.ndarray, q_hi: np.ndarray) -> list[str]:
    """The tool off the polyline through the waypoints by more than the plan's own tolerance
    (``options.path_tolerance.position``) at 1 kHz on the on-path stretch, and joints nearer
    their URDF limits ``q_lo``, ``q_hi`` than the plan's default margin (a fraction of the
    range; the transit's samples left out when the start posture is itself that near)."""
    problems: list[str] = []
    traj = plan["trajectory"]
    t, q, qd = (np.asarray(traj[k], float) for k in ("t", "q", "qd"))
    if len(t) < 2:
        return problems
    tol = ((plan.get("options") or {}).get("path_tolerance") or {}).get("position")
    if tol is not None:
        t0, t1 = _on_path_window(plan, t)
        T = np.arange(t0, t1, 1.0 / RATE_HZ)
        P = np.array([p.translation for p in tool_poses(plan, _hermite_at(t, q, qd, T))])
        corners = np.array([w["position"] for w in plan["waypoints"]], float)
        d = _polyline_distance(P, corners)
        k = int(np.argmax(d))
        if d[k] > tol + HERMITE_SLACK:
            problems.append(
                f"tool {1e3 * d[k]:.3f} mm off the waypoints' polyline at t = {T[k]:.3f} s"
                f" (tolerance {1e3 * tol:.3g} mm, 1 kHz)"
            )
    margin = (plan.get("joint_margin") or {}).get("default_fraction")
    finite = np.isfinite(q_lo) & np.isfinite(q_hi)
    if margin and finite.any():
        T = np.arange(t[0], t[-1], 1.0 / RATE_HZ)
        X = _hermite_at(t, q, qd, T)[:, finite]
        lo, hi = q_lo[finite], q_hi[finite]
        frac = np.minimum(X - lo, hi - X) / (hi - lo)
        if frac[0].min() < margin and plan.get("phases"):  # a start inside the margin
            end = next(p["t_end"] for p in plan["phases"] if p["name"] == "transit")
            frac = frac[T > end]
        if frac.size and frac.min() < margin - 1e-9:
            i, j = np.unravel_index(np.argmin(frac), frac.shape)
            name = np.asarray(plan["joint_names"])[finite][j]
            problems.append(
                f"joint {name} {100 * frac[i, j]:.3f} % of its range from a limit at"
                f" t = {T[i]:.3f} s (default margin {100 * margin:.3g} %)"
            )
    return problems


def check_plan(plan: Mapping[str, Any]) -> list[str]:
    """Every way ``plan`` (a successful ``irmt.plan/1`` dict) breaks the contract; [] if none."""
    problems: list[str] = []
    traj = plan["trajectory"]
    t, q = np.asarray(traj["t"], float), np.asarray(traj["q"], float)
    qd, qdd = np.asarray(traj["qd"], float), np.asarray(traj["qdd"], float)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(qdd))):
        return ["non-finite samples"]
    if np.any(np.diff(t) <= 0):
        problems.append("times do not increase")
    lim = plan["limits"]
    lo = np.array([-np.inf if v is None else v for v in lim["q_min"]])
    hi = np.array([np.inf if v is None else v for v in lim["q_max"]])
    # the URDF's own limits, read fresh (the plan's may not be trusted either)
    model = _fresh_model(plan["urdf"], tuple(plan.get("package_dirs") or ()))
    for j, name in enumerate(plan["joint_names"]):
        joint = model.joints[model.getJointId(name)]
        if joint.nq == 1:
            lo[j] = max(lo[j], model.lowerPositionLimit[joint.idx_q])
            hi[j] = min(hi[j], model.upperPositionLimit[joint.idx_q])
    if np.any(q < lo) or np.any(q > hi):
        k, j = np.argwhere((q < lo) | (q > hi))[0]
        excess = max(lo[j] - q[k, j], q[k, j] - hi[j])
        problems.append(f"position limit of {plan['joint_names'][j]} broken by {excess:.3g}")
    v_max, a_max = np.asarray(lim["v_max"], float), np.asarray(lim["a_max"], float)
    if np.any(np.abs(qd) > v_max * (1 + 1e-9)):
        problems.append(f"velocity limit broken by {np.max(np.abs(qd) / v_max) - 1:.3g} (rel.)")
    if np.any(np.abs(qdd) > a_max * (1 + 1e-9)):
        problems.append(
            f"acceleration limit broken by {np.max(np.abs(qdd) / a_max) - 1:.3g} (rel.)"
        )
    # qd consistent with q: with |qdd| <= a_max between two samples, the trapezoid rule is
    # off by at most a_max dt^2 / 4, whatever the acceleration does in between
    if len(t) > 1:
        dt = np.diff(t)[:, None]
        resid = np.diff(q, axis=0) - dt * (qd[:-1] + qd[1:]) / 2
        bound = a_max * dt**2 / 4 * (1 + 1e-6) + 1e-12
        if np.any(np.abs(resid) > bound):
            i, j = np.unravel_index(np.argmax(np.abs(resid) / bound), resid.shape)
            problems.append(
                f"qd inconsistent with q at sample {i}, joint {j}: {resid[i, j]:.3g} rad off the"
                f" trapezoid rule, bound {bound[i, j]:.3g}"
            )
    # every waypoint met in order, by FK of the dense motion
    dense = _dense(t, q, qd) if len(t) > 1 else q
    poses = tool_poses(plan, dense)
    pos = np.array([p.translation for p in poses])
    rots = [p.rotation for p in poses]
    k = 0
    for i, wp in enumerate(plan["waypoints"]):
        target = np.asarray(wp["position"], float)
        quat = np.asarray(wp["quaternion"], float)
        r = pin.Quaternion(quat[3], *quat[:3]).normalized().matrix()
        d = np.linalg.norm(pos[k:] - target, axis=1)
        near = np.flatnonzero(d <= POSITION_TOL)
        ang = np.array([np.linalg.norm(pin.log3(r.T @ rots[k + j])) for j in near])
        hits = near[ang <= ORIENTATION_TOL] if near.size else near
        if not hits.size:
            worst = f", orientation off by {np.degrees(ang.min()):.2f} deg" if near.size else ""
            problems.append(
                f"waypoint {i} not met in order (closest {1e3 * d.min():.2f} mm{worst})"
            )
            break
        k += int(hits[0])
    return problems + path_problems(plan, lo, hi)
