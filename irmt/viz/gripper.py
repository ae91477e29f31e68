"""The gripper in the viewer: the fingers close over the grasp dwell and open over the release.

A :class:`robots.Robot` is a model reduced to the arm joints: its finger joints are locked at
``Robot.locked`` (the hand open) and the finger links' geometry hangs rigidly on the last arm
joint. :func:`finger_rig` rebuilds the URDF's full kinematic model (``pinocchio``, no meshes)
to place that geometry for any value of the finger joints: a finger joint is a locked one-
coordinate joint (prismatic or revolute) below the joint that carries the tool frame; its open
value is the locked one, its closed value the joint limit that brings the finger's links
nearest the tool's approach axis (the line the fingers close on; the lower limit for a
Panda's finger slides, which the physics replay also commands; the limit farther from the
open value when both are as near), unless given. A hand locked at its closed limit has nothing
to close, and a bare flange (UR5) has no finger joint: the rig is ``None``, nothing changes.

:func:`gripper_closure` turns a phased plan (``plan["phases"]``, each holding a gripper command)
into a closure in [0, 1] per time [s] (0 open, 1 closed): where the command changes the
closure moves linearly over that phase (the grasp and release dwells), else it holds.
:func:`contact_closure` finds where closing fingers first touch the grasped part (a drawer's
handle bar, a cup), so the page's hand stops on it as the physics replay's does, instead of
closing through it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from irmt.viz.errors import PlanInputError
from retarget.world.layout import shape_geometry

__all__ = ["FingerRig", "contact_closure", "finger_rig", "gripper_closure", "sim_closure"]


@dataclass(frozen=True, eq=False)
class FingerRig:
    """How a robot's finger geometry moves with its locked finger joints.

    ``joints``: the finger joints' names (URDF); ``open`` / ``closed`` (k,) their values [m or
    rad] with the hand open (``Robot.locked``) and closed; ``geometry`` the indices of the
    moving geometry objects in the viewer's geometry model and ``parent_joints`` their parent
    joints in the robot's reduced model. :meth:`placements` gives each object's placement
    relative to its parent joint [m] for a closure in [0, 1].
    """

    joints: tuple[str, ...]
    open: np.ndarray
    closed: np.ndarray
    geometry: tuple[int, ...]
    parent_joints: tuple[int, ...]
    full_model: pin.Model
    q_open: np.ndarray  # (full nq,) the full model's configuration with the hand open
    finger_q: np.ndarray  # (k,) index of each finger joint in q_open
    anchors: tuple[tuple[int, int], ...]  # per geometry: (full joint id, full frame id)
    offsets: tuple[np.ndarray, ...]  # per geometry: 4x4, frame -> geometry [m]

    def values(self, closure: float) -> np.ndarray:
        """The finger joint values (k,) [m or rad] at ``closure`` (0 open, 1 closed)."""
        c = float(np.clip(closure, 0.0, 1.0))
        return self.open + c * (self.closed - self.open)

    def placements(self, closure: float) -> np.ndarray:
        """(G, 4, 4): each moving geometry object's placement relative to its parent joint in
        the reduced model [m], the fingers at ``closure``."""
        q = self.q_open.copy()
        q[self.finger_q] = self.values(closure)
        data = self.full_model.createData()
        pin.forwardKinematics(self.full_model, data, q)
        pin.updateFramePlacements(self.full_model, data)
        out = np.empty((len(self.geometry), 4, 4))
        for k, ((jid, fid), offset) in enumerate(zip(self.anchors, self.offsets, strict=True)):
            rel = (data.oMi[jid].inverse() * data.oMf[fid]).homogeneous
            out[k] = rel @ offset
        return out

    def closure_of_sum(self, total: np.ndarray) -> np.ndarray:
        """Closure in [0, 1] from the sum of the finger joint values (what a physics trial
        records as its gripper state), linear between the open and closed sums."""
        span = float(np.sum(self.closed) - np.sum(self.open))
        if abs(span) < 1e-12:
            return np.zeros_like(np.asarray(total, float))
        return np.clip((np.asarray(total, float) - np.sum(self.open)) / span, 0.0, 1.0)


def _descendants_of(model: pin.Model, ancestor: int, jid: int) -> bool:
    while jid > 0:
        jid = model.parents[jid]
        if jid == ancestor:
            return True
    return ancestor == 0


def finger_rig(
    robot: Any,
    geometry: pin.GeometryModel | None,
    closed: Mapping[str, float] | None = None,
) -> FingerRig | None:
    """The rig moving ``geometry``'s finger objects (a geometry model of the reduced
    ``robot``: its visual or collision model), or None when the robot has no locked finger
    joint under its tool or none of that geometry hangs on a finger link.

    ``closed``: finger joint name -> closed value [m or rad] (default: the joint limit that
    brings the finger nearest the tool's approach axis, see the module doc). Raises
    :class:`PlanInputError` when ``closed`` names a joint that is no finger joint or gives a
    value outside the joint's limits.
    """
    locked = dict(getattr(robot, "locked", None) or {})
    urdf = getattr(robot, "urdf_path", "")
    if geometry is None or not locked or not urdf:
        return None
    try:
        full = pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError, OSError):
        return None
    red = robot.model
    tool_parent = red.names[red.frames[robot.tool_frame_id].parentJoint]
    hand = full.getJointId(tool_parent) if full.existJointName(tool_parent) else full.njoints
    if hand >= full.njoints:
        return None
    q_open, fingers = _locked_fingers(full, red, locked, hand)
    keep, opened, shut = _finger_travel(full, robot, q_open, fingers, dict(closed or {}))
    if not keep:
        return None
    geo, parents, anchors, offsets = _finger_geometry(full, red, geometry, keep)
    if not geo:
        return None
    return FingerRig(
        joints=tuple(full.names[j] for j in keep),
        open=np.array(opened),
        closed=np.array(shut),
        geometry=tuple(geo),
        parent_joints=tuple(parents),
        full_model=full,
        q_open=q_open,
        finger_q=np.array([full.idx_qs[j] for j in keep], int),
        anchors=tuple(anchors),
        offsets=tuple(offsets),
    )


def _locked_fingers(full: pin.Model, red: pin.Model, locked: Mapping[str, float], hand: int):
    """(the full model's open posture: the locked joints at their values; the finger joints:
    one-coordinate locked joints under ``hand`` that the reduced model ``red`` lacks)."""
    q_open = pin.neutral(full)
    fingers: list[int] = []
    for jid in range(1, full.njoints):
        name = full.names[jid]
        nq, iq = full.nqs[jid], full.idx_qs[jid]
        if name in locked and nq == 1:
            q_open[iq] = float(locked[name])
            if _descendants_of(full, hand, jid) and name not in red.names:
                fingers.append(jid)
        elif name in locked and nq == 2 and full.nvs[jid] == 1:
            a = float(locked[name])
            q_open[iq : iq + 2] = np.cos(a), np.sin(a)
    return q_open, fingers


def _finger_travel(
    full: pin.Model, robot: Any, q_open: np.ndarray, fingers: list[int], closed: dict
) -> tuple[list[int], list[float], list[float]]:
    """(the finger joints that move, their open and closed values [m or rad]): ``closed``'s
    value when given (checked against the limits), else the closing limit; raises
    :class:`PlanInputError` for a ``closed`` entry that is no finger joint or out of range."""
    names = [full.names[j] for j in fingers]
    unknown = sorted(set(closed) - set(names))
    if unknown:
        raise PlanInputError(
            f"gripper closed values name {unknown}, which are not finger joints of"
            f" {robot.name!r} (finger joints: {names}); give values for those"
        )
    opened, shut, keep = [], [], []
    for jid, name in zip(fingers, names, strict=True):
        iq = full.idx_qs[jid]
        lo, hi = float(full.lowerPositionLimit[iq]), float(full.upperPositionLimit[iq])
        o = float(q_open[iq])
        if name in closed:
            c = float(closed[name])
            if not (np.isfinite(c) and lo - 1e-9 <= c <= hi + 1e-9):
                raise PlanInputError(
                    f"gripper closed value {c} for {name!r} lies outside its limits"
                    f" [{lo:g}, {hi:g}]; give a value within them"
                )
        else:
            ends = [v for v in (lo, hi) if np.isfinite(v) and abs(v) < 1e6]
            if not ends:
                continue  # an unlimited joint has no "closed": leave it as it is
            c = _closing_limit(full, robot, q_open, jid, ends, o)
        if abs(c - o) < 1e-12:
            continue
        keep.append(jid)
        opened.append(o)
        shut.append(c)
    return keep, opened, shut


def _finger_geometry(
    full: pin.Model, red: pin.Model, geometry: pin.GeometryModel, keep: list[int]
) -> tuple[list, list, list, list]:
    """(geometry object indices, their reduced-model parent joints, (full joint, full frame)
    anchors, 4x4 offsets in the joint frame) of the geometry that moves with a kept finger
    joint (a finger and what hangs on it)."""
    moving = {j for j in range(1, full.njoints) if any(_descendants_of(full, f, j) for f in keep)}
    moving |= set(keep)
    geo, parents, anchors, offsets = [], [], [], []
    for k, g in enumerate(geometry.geometryObjects):
        if g.parentFrame >= len(red.frames) or g.parentFrame == 0:
            continue
        fname = red.frames[g.parentFrame].name
        if not full.existFrame(fname):
            continue
        fid = full.getFrameId(fname)
        if full.frames[fid].parentJoint not in moving:
            continue
        jname = red.names[g.parentJoint]
        if g.parentJoint != red.frames[g.parentFrame].parentJoint:
            continue
        jid = full.getJointId(jname) if g.parentJoint > 0 else 0
        if jid >= full.njoints:
            continue
        frame_in_joint = red.frames[g.parentFrame].placement
        geo.append(k)
        parents.append(int(g.parentJoint))
        anchors.append((int(jid), int(fid)))
        offsets.append((frame_in_joint.inverse() * g.placement).homogeneous)
    return geo, parents, anchors, offsets


def _closing_limit(
    full: pin.Model, robot: Any, q_open: np.ndarray, jid: int, ends: list[float], o: float
) -> float:
    """The limit of finger joint ``jid`` at which the frames moving with it lie nearest (on
    average) the tool's approach axis through the tool point; the one farther from the open
    value ``o`` on a tie (a single revolute link whose frame sits on its own axis)."""
    tool = robot.tool_frame
    if len(ends) < 2 or not full.existFrame(tool):
        return max(ends, key=lambda v: abs(v - o))
    axis = np.asarray(robot.approach_axis, float)
    moving = [
        f
        for f in range(len(full.frames))
        if full.frames[f].parentJoint == jid
        or _descendants_of(full, jid, full.frames[f].parentJoint)
    ]
    data = full.createData()
    spread = []
    for v in ends:
        q = q_open.copy()
        q[full.idx_qs[jid]] = v
        pin.framesForwardKinematics(full, data, q)
        m = data.oMf[full.getFrameId(tool)]
        a = m.rotation @ axis
        d = [data.oMf[f].translation - m.translation for f in moving]
        spread.append(float(np.mean([np.linalg.norm(x - (x @ a) * a) for x in d])))
    if abs(spread[0] - spread[1]) < 1e-6:
        return max(ends, key=lambda v: abs(v - o))
    return ends[int(np.argmin(spread))]


def gripper_closure(plan: Mapping[str, Any], times: Sequence[float]) -> np.ndarray | None:
    """The gripper's closure (N,) in [0, 1] at ``times`` [s from the trajectory's start] of a
    phased plan, or None for a plan without phases (the hand stays as it is drawn, open).

    Each phase holds a gripper command (``"open"`` / ``"close"``); where it changes from the
    phase before, the closure ramps linearly over that phase (the grasp dwell closes the
    hand, the release opens it); the first phase's command holds from the start.
    """
    phases = plan.get("phases")
    t = np.asarray(times, float)
    if not phases:
        return None
    traj = plan.get("trajectory") or {}
    t0 = float(traj["t"][0]) if traj.get("t") else 0.0
    knots_t: list[float] = []
    knots_c: list[float] = []
    state: float | None = None
    for i, ph in enumerate(phases):
        if not isinstance(ph, Mapping) or ph.get("gripper") not in ("open", "close"):
            raise PlanInputError(
                f"{plan.get('_origin', 'plan')}: phases[{i}] needs 'gripper' 'open' or"
                " 'close'; write the plan with `irmt plan --start-q`"
            )
        target = 1.0 if ph["gripper"] == "close" else 0.0
        a = float(ph.get("t_start", 0.0)) - t0
        b = float(ph.get("t_end", a + t0)) - t0
        if state is None:
            knots_t.append(a)
            knots_c.append(target)
        elif target != state:
            knots_t += [a, max(b, a + 1e-9)]
            knots_c += [state, target]
        state = target
    return np.interp(t, knots_t, knots_c)


def sim_closure(rig: FingerRig, gripper: Sequence[float]) -> np.ndarray:
    """Closure (N,) from a physics trial's recorded gripper state (the finger values'
    sum per sample, ``SimResult.states["gripper"]``)."""
    return rig.closure_of_sum(np.asarray(gripper, float))


def contact_closure(
    rig: FingerRig,
    robot: Any,
    q: np.ndarray,
    shapes: Sequence[tuple[Any, np.ndarray]],
    steps: int = 40,
) -> float:
    """The largest closure in [0, 1] at which ``rig``'s geometry (a rig built on the robot's
    collision model) does not yet touch ``shapes`` [(fixture Shape, 4x4 base-frame pose [m])],
    with the arm at configuration ``q`` (nq,): where the fingers stop on the grasped part.
    1 when they close on nothing (or already touch it open), to within 1/``steps`` / 2**10."""
    if not shapes or robot.collision_model is None:
        return 1.0
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, q)
    parts = [(shape_geometry(sh), _transform(pose)) for sh, pose in shapes]
    objs = [robot.collision_model.geometryObjects[g].geometry for g in rig.geometry]
    req, res = coal.DistanceRequest(), coal.DistanceResult()

    def touching(c: float) -> bool:
        rel = rig.placements(c)
        for k, pj in enumerate(rig.parent_joints):
            tf = _transform(data.oMi[pj].homogeneous @ rel[k])
            for geom, where in parts:
                res.clear()
                if coal.distance(objs[k], tf, geom, where, req, res) <= 0.0:
                    return True
        return False

    if touching(0.0):
        return 1.0
    grid = np.linspace(0.0, 1.0, steps + 1)
    hit = next((i for i in range(1, len(grid)) if touching(float(grid[i]))), None)
    if hit is None:
        return 1.0
    lo, hi = float(grid[hit - 1]), float(grid[hit])
    for _ in range(10):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if touching(mid) else (mid, hi)
    return lo


def _transform(m: np.ndarray):
    m = np.asarray(m, float)
    return coal.Transform3s(m[:3, :3].copy(), m[:3, 3].copy())
