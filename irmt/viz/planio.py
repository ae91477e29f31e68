"""Reading plans for viewing: the ``irmt.plan/1`` dict, its robot, and its timed motion.

Every viewer function takes a plan as a JSON dict (``Plan.to_json()``), a ``Plan`` (anything with
``to_json()``) or a path to ``plan.json``; :func:`read_plan` turns each into the dict and checks
the keys a viewer needs. Positions are in the robot's URDF root frame [m], times [s], joint
coordinates one per ``joint_names`` entry [rad or m] (angles for continuous joints).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from irmt.viz.errors import PlanInputError, PlanRobotError
from retarget.planfile.reader import PLAN_SCHEMA, PlanFile, PlanFileError
from robots import MeshNotFoundError, RobotError, builtin_arms, load_robot
from robots.reference import UrdfReferenceError, resolve_urdf

__all__ = [
    "PLAN_SCHEMA",
    "Motion",
    "ViewRobot",
    "load_plan_robot",
    "plan_motion",
    "read_plan",
]

log = logging.getLogger(__name__)


def read_plan(
    plan: Any, *, origin: str | None = None, phase_names: Sequence[str] | None = None
) -> dict[str, Any]:
    """The plan as an ``irmt.plan/1`` dict (not copied deeply; never modified here).

    ``plan`` is a dict, an object with ``to_json()`` (a ``retarget.Plan``), or a path to a JSON
    file; it is checked by :class:`retarget.planfile.reader.PlanFile`. Raises
    :class:`PlanInputError` naming the file when it cannot be read, is not JSON, or lacks the
    schema or the keys a viewer needs. ``phase_names``: the names a dict's ``phases`` may
    carry (default the plan's; a physics replay's include its settle).
    """
    try:
        if isinstance(plan, (str, os.PathLike)):
            checked = PlanFile.read(plan, origin=origin)
        elif hasattr(plan, "to_json") and not isinstance(plan, Mapping):
            checked = PlanFile.from_json(
                plan.to_json(), origin=origin or "plan", phase_names=phase_names
            )
        else:
            checked = PlanFile.from_json(plan, origin=origin or "plan", phase_names=phase_names)
    except PlanFileError as exc:
        raise PlanInputError(str(exc)) from None
    out = dict(checked.data)
    out.setdefault("_origin", checked.origin)
    return out


@dataclass(frozen=True, eq=False)
class ViewRobot:
    """A plan's robot as the viewer shows it.

    ``geometry`` says what the viewer draws: ``"visual"`` (the URDF's visual meshes),
    ``"collision"`` (visual meshes missing: the collision geometry instead) or ``"shapes"``
    (no mesh at all: a cylinder per link segment and a sphere per joint). ``warnings`` says why
    when it is not ``"visual"``.
    """

    robot: Any  # robots.Robot
    geometry: str
    warnings: tuple[str, ...] = ()


def load_plan_robot(plan: Mapping[str, Any]) -> ViewRobot:
    """Load the robot a plan names, with the same arm joints and tool frame.

    A built-in name is loaded by name (its described locked joints and limits), anything else
    from ``plan["urdf"]`` with ``plan["package_dirs"]``. Missing visual meshes fall back to the
    collision geometry, missing collision meshes to simple shapes, each with a warning (logged
    and returned); a robot that cannot be loaded at all raises :class:`PlanRobotError`.
    """
    origin = plan.get("_origin", "plan")
    name = plan.get("robot")
    urdf = plan.get("urdf")
    source = _robot_source(plan, origin)
    kwargs: dict[str, Any] = {
        "package_dirs": tuple(plan.get("package_dirs") or ()),
        "tool_frame": plan.get("tool_frame"),
    }
    if plan.get("joint_names"):
        kwargs["arm_joints"] = list(plan["joint_names"])
    warnings: list[str] = []
    try:
        try:
            robot = load_robot(source, geometry="full", **kwargs)
        except MeshNotFoundError as exc:
            msg = (
                f"robot {name!r}: meshes missing ({exc.kind} mesh {exc.mesh!r}); drawing simple"
                " shapes per link instead (pass --package-dir to find the meshes)"
            )
            log.warning("%s", msg)
            warnings.append(msg)
            robot = load_robot(source, geometry="none", **kwargs)
    except RobotError as exc:
        raise PlanRobotError(
            f"{origin}: the plan's robot {name!r} (URDF {urdf!r}) cannot be loaded: {exc}"
        ) from exc
    geometry = _geometry_shown(robot, warnings)
    _check_plan_joints(plan, robot, origin)
    return ViewRobot(robot=robot, geometry=geometry, warnings=tuple(warnings))


def _robot_source(plan: Mapping[str, Any], origin: str) -> str:
    """What :func:`robots.load_robot` loads for the plan: a built-in name, or a URDF path (a
    portable ``urdf_ref`` resolved near the plan file)."""
    name = plan.get("robot")
    urdf = plan.get("urdf")
    arms = builtin_arms()
    source: str | None
    if plan.get("urdf_ref"):  # a portable reference: resolved here
        where = Path(str(origin))
        try:
            path, builtin = resolve_urdf(
                plan["urdf_ref"],
                plan.get("urdf_sha256"),
                package_dirs=plan.get("package_dirs") or (),
                near=[where.parent] if where.is_file() else [],
                fallback=urdf,
                what=f"{origin}: the plan's URDF",
            )
        except UrdfReferenceError as exc:
            raise PlanRobotError(str(exc)) from exc
        source = builtin or str(path)
    elif name in arms and (not urdf or Path(urdf).resolve() == arms[name].urdf.resolve()):
        source = name
    else:
        source = urdf or name
    if not source:
        raise PlanInputError(f"{origin}: names no robot (keys 'robot' and 'urdf' are empty)")
    return source


def _geometry_shown(robot: Any, warnings: list[str]) -> str:
    """What the viewer draws of ``robot``: ``"visual"``, ``"collision"`` or ``"shapes"``; a
    fallback's reason is logged and appended to ``warnings``."""
    if robot.visual_model is not None:
        geometry = "visual"
    elif robot.collision_model is not None:
        geometry = "collision"
        msg = f"robot {robot.name!r}: visual meshes missing; showing the collision geometry instead"
        log.warning("%s", msg)
        warnings.append(msg)
    else:
        geometry = "shapes"
        if not warnings:
            msg = f"robot {robot.name!r}: no geometry loaded; drawing simple shapes per link"
            log.warning("%s", msg)
            warnings.append(msg)
    return geometry


def _check_plan_joints(plan: Mapping[str, Any], robot: Any, origin: str) -> None:
    """The plan's joint names and row widths match the loaded robot's arm joints; raises
    :class:`PlanRobotError`."""
    nj = plan.get("joint_names")
    if nj and tuple(nj) != tuple(robot.joint_names):
        raise PlanRobotError(
            f"{origin}: the plan's joints {list(nj)} differ from the loaded robot's"
            f" {list(robot.joint_names)}; re-plan with this URDF"
        )
    traj = plan.get("trajectory")
    width = len(robot.joint_names)
    rows = [("trajectory.q", traj["q"][0])] if traj and traj.get("q") else []
    rows += [("q_waypoints", plan["q_waypoints"][0])] if plan.get("q_waypoints") else []
    for what, row in rows:
        if len(row) != width:
            raise PlanRobotError(
                f"{origin}: {what} rows hold {len(row)} joint values but robot {robot.name!r} has"
                f" {width} arm joints {list(robot.joint_names)}; re-plan with this URDF"
            )


@dataclass(frozen=True, eq=False)
class Motion:
    """A plan's timed joint motion resampled for viewing.

    ``t`` (N,) [s] from 0 at uniform steps of ``1 / fps`` (the last one at the trajectory's
    end), ``angles`` (N, nv) [rad or m] one column per joint. A plan without a trajectory gives
    one sample: its first reached waypoint's posture (or ``None`` from :func:`plan_motion`).
    """

    t: np.ndarray
    angles: np.ndarray
    fps: float

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0


def plan_motion(plan: Mapping[str, Any], fps: float = 30.0) -> Motion | None:
    """The plan's trajectory resampled at ``fps`` [1/s] (cubic Hermite with the plan's ``qd``
    when given, else linear), keeping the real timing; ``None`` if the plan has no motion."""
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    traj = plan.get("trajectory")
    if traj is None:
        qw = plan.get("q_waypoints") or []
        if not qw:
            return None
        a = np.asarray(qw[0], float)[None, :]
        return Motion(t=np.zeros(1), angles=a, fps=fps)
    t = np.asarray(traj["t"], float)
    q = np.asarray(traj["q"], float)
    qd = traj.get("qd")
    t = t - t[0]
    duration = float(t[-1])
    if duration <= 0 or len(t) == 1:
        return Motion(t=np.zeros(1), angles=q[:1].copy(), fps=fps)
    n = int(np.floor(duration * fps + 1e-9)) + 1
    ts = np.arange(n) / fps
    if ts[-1] < duration - 1e-9:
        ts = np.append(ts, duration)
    if qd is not None and np.shape(qd) == q.shape:
        keep = np.r_[True, np.diff(t) > 1e-12]
        spline = CubicHermiteSpline(t[keep], q[keep], np.asarray(qd, float)[keep], axis=0)
        a = spline(ts)
    else:
        a = np.stack([np.interp(ts, t, q[:, j]) for j in range(q.shape[1])], axis=1)
    return Motion(t=ts, angles=a, fps=fps)
