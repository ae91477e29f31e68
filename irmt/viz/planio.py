"""Reading plans for viewing: the ``irmt.plan/1`` dict, its robot, and its timed motion.

Every viewer function takes a plan as a JSON dict (``Plan.to_json()``), a ``Plan`` (anything with
``to_json()``) or a path to ``plan.json``; :func:`read_plan` turns each into the dict and checks
the keys a viewer needs. Positions are in the robot's URDF root frame [m], times [s], joint
coordinates one per ``joint_names`` entry [rad or m] (angles for continuous joints).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from irmt.viz.errors import PlanInputError, PlanRobotError
from predictor import jsonfile

__all__ = [
    "PLAN_SCHEMA",
    "Motion",
    "ViewRobot",
    "load_plan_robot",
    "plan_motion",
    "read_plan",
]

log = logging.getLogger(__name__)

PLAN_SCHEMA = "irmt.plan/1"
_REQUIRED = ("robot", "waypoints")

MAX_DURATION = 3600.0
"""[s] Longest trajectory the viewer replays (it samples every frame; an hour at 30 fps)."""

MAX_SAMPLES = 2_000_000
"""Most trajectory samples a plan file may hold."""


def _check_plan(data: Any, origin: str) -> None:
    """Check the fields a viewer reads, by path (``trajectory.q[3][1]``), before any array is
    built or any motion resampled; raises :class:`PlanInputError`."""

    def err(msg: str) -> PlanInputError:
        return PlanInputError(f"{origin}: {msg}")

    class _E(PlanInputError):
        def __init__(self, msg: str) -> None:
            super().__init__(f"{origin}: {msg}; write the plan with `irmt plan`")

    for key in ("robot", "urdf", "tool_frame"):
        v = data.get(key)
        if v is not None and not isinstance(v, str):
            raise err(f"{key}: expected text, got {type(v).__name__}")
    pdirs = data.get("package_dirs")
    if pdirs is not None and (
        not isinstance(pdirs, list) or not all(isinstance(p, str) for p in pdirs)
    ):
        raise err("package_dirs: expected a list of folder paths (text)")
    names = data.get("joint_names")
    if names is not None:
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise err("joint_names: expected a list of joint names (text)")
        if len(set(names)) != len(names):
            raise err(f"joint_names: names repeat ({names})")
    nj = len(names) if names else None
    wps = data["waypoints"]
    if not isinstance(wps, list):
        raise err("'waypoints' must be a list of waypoint objects")
    for i, w in enumerate(wps):
        if not isinstance(w, Mapping):
            raise err(f"waypoints[{i}]: expected an object, got {type(w).__name__}")
        for key, n in (("position", 3), ("quaternion", 4)):
            if key in w:
                jsonfile.numbers(w[key], f"waypoints[{i}].{key}", _E, ndim=1, shape=(n,))
    for key in ("start_point",):
        if data.get(key) is not None:
            jsonfile.numbers(data[key], key, _E, ndim=1, shape=(3,))
    if data.get("bearing") is not None:
        jsonfile.number(data["bearing"], "bearing", _E, unit="rad")
    qw = data.get("q_waypoints")
    if qw is not None:
        jsonfile.numbers(qw, "q_waypoints", _E, ndim=2, shape=(None, nj), max_size=10**6)
    traj = data.get("trajectory")
    if traj is None:
        return
    if not isinstance(traj, Mapping) or "t" not in traj or "q" not in traj:
        raise err("'trajectory' must be an object holding numeric 't' and 'q' (or null)")
    dims = jsonfile.shape_of(traj["t"], "trajectory.t", _E, 1)
    if not dims or dims[0] == 0:
        raise err("trajectory.t is empty; expected (N,) times [s] with N >= 1")
    if dims[0] > MAX_SAMPLES:
        raise err(f"trajectory.t holds {dims[0]:,} samples, more than {MAX_SAMPLES:,}")
    jsonfile.numbers(traj["t"], "trajectory.t", _E, ndim=1)
    n = dims[0]
    qdims = jsonfile.shape_of(traj["q"], "trajectory.q", _E, 2)
    if qdims[0] != n or len(qdims) < 2:
        raise err(
            f"trajectory t has shape ({n},) and q {qdims}; expected (N,) and (N, joints) with"
            " N >= 1"
        )
    for key in ("q", "qd", "qdd"):
        if traj.get(key) is None and key != "q":
            continue
        jsonfile.numbers(traj[key], f"trajectory.{key}", _E, ndim=2, shape=(n, nj))
    t = np.asarray(traj["t"], float)
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        k = int(back[0]) + 1
        raise err(
            f"trajectory.t[{k}] = {t[k]:g} s comes before trajectory.t[{k - 1}]; times must"
            " not decrease"
        )
    if t[-1] - t[0] > MAX_DURATION:
        raise err(
            f"trajectory lasts {t[-1] - t[0]:.3g} s, more than the {MAX_DURATION:g} s the"
            " viewer replays; check its times (seconds)"
        )
    if nj is None:
        width = len(traj["q"][0])
        if qw and len(qw[0]) != width:
            raise err(f"q_waypoints rows hold {len(qw[0])} joints, trajectory.q rows {width}")


def read_plan(plan: Any, *, origin: str | None = None) -> dict[str, Any]:
    """The plan as an ``irmt.plan/1`` dict (not copied deeply; never modified here).

    ``plan`` is a dict, an object with ``to_json()`` (a ``retarget.Plan``), or a path to a JSON
    file. Raises :class:`PlanInputError` naming the file when it cannot be read, is not JSON, or
    lacks the schema or the keys a viewer needs.
    """
    if isinstance(plan, (str, os.PathLike)):
        path = Path(plan)
        origin = origin or str(path)
        if not path.is_file() and not path.is_dir():
            raise PlanInputError(
                f"{origin}: cannot read the plan file (it does not exist); give the plan.json"
                " written by `irmt plan` (Plan.save)"
            )
        data = jsonfile.read_json(path, what="plan file", error=PlanInputError, label=origin)
    elif hasattr(plan, "to_json") and not isinstance(plan, Mapping):
        data = plan.to_json()
        origin = origin or "plan"
    else:
        data = plan
        origin = origin or "plan"
    if not isinstance(data, Mapping):
        raise PlanInputError(f"{origin}: a plan is a JSON object, got {type(data).__name__}")
    schema = data.get("schema")
    if schema != PLAN_SCHEMA:
        raise PlanInputError(
            f"{origin}: schema is {schema!r}, this version of irmt reads {PLAN_SCHEMA!r}; write"
            " the plan with this version of irmt (`irmt plan`)"
        )
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise PlanInputError(f"{origin}: missing key(s) {missing} of an irmt.plan/1 plan")
    _check_plan(data, origin)
    out = dict(data)
    out.setdefault("_origin", origin)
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
    from robots import MeshNotFoundError, RobotError, builtin_arms, load_robot

    origin = plan.get("_origin", "plan")
    name = plan.get("robot")
    urdf = plan.get("urdf")
    arms = builtin_arms()
    source: str | None
    if plan.get("urdf_ref"):  # a portable reference (irmt >= round 2): resolved here
        from robots.reference import UrdfReferenceError, resolve_urdf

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
    return ViewRobot(robot=robot, geometry=geometry, warnings=tuple(warnings))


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
        from scipy.interpolate import CubicHermiteSpline

        keep = np.r_[True, np.diff(t) > 1e-12]
        spline = CubicHermiteSpline(t[keep], q[keep], np.asarray(qd, float)[keep], axis=0)
        a = spline(ts)
    else:
        a = np.stack([np.interp(ts, t, q[:, j]) for j in range(q.shape[1])], axis=1)
    return Motion(t=ts, angles=a, fps=fps)
