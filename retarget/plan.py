"""The pipeline: a prediction, a scene and a robot to a timed joint trajectory (a :class:`Plan`).

``plan_interaction`` runs, in order: the start point (the region centre deprojected through the
camera, or a stated placement), the grasp preset of the motion, the Cartesian waypoints, QP IK
along them, and TOPP-RA. Each stage is its own module; this one only wires them and records
what each produced. An unreachable waypoint is a result (``success`` False, ``fraction`` < 1,
``failure`` says where and why); a trajectory that breaks a limit is never returned.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from predictor.command import Command
from predictor.prediction import Prediction
from predictor.region import square_crop
from robots import Robot

from .errors import PlanningError
from .grasp import GraspPreset, grasp_presets
from .ik import IkOptions, JointPath, solve_path
from .objects import ObjectSolid, object_solid
from .scene import STANDARD_HEIGHT, Scene, locate_start
from .timing import TimingOptions, Trajectory, ensure_toppra, time_parameterize
from .waypoints import CartesianPath, build_waypoints

__all__ = ["PLAN_SCHEMA", "Placement", "Plan", "PlanOptions", "plan_interaction"]

log = logging.getLogger(__name__)

PLAN_SCHEMA = "irmt.plan/1"
POINT_COUNTS = (32, 16, 8, 4)


@dataclass(frozen=True)
class Placement:
    """Where the interaction starts when no camera scene is given.

    The object stands ``distance`` [m] from the base origin along the horizontal bearing
    ``bearing`` [rad] (0 = the base's x axis, positive towards +y), its interaction point
    ``height`` [m] above the base frame's origin.

    ``anchor`` says which point of the interaction that distance measures. "object" (default):
    the object's front, taken as the farthest point of the motion along the bearing — the hand
    never passes the front of a closed drawer or cupboard — so a pull or a revolute open starts
    at ``distance`` while a push or a revolute close, which ends at the closed front, starts
    nearer by the motion's depth. "start": the start point itself stands at ``distance``.
    """

    distance: float = 0.6
    height: float = STANDARD_HEIGHT
    bearing: float = 0.0
    anchor: str = "object"

    def __post_init__(self) -> None:
        vals = (self.distance, self.height, self.bearing)
        if not all(math.isfinite(v) for v in vals) or self.distance <= 0:
            raise PlanningError(
                f"Placement(distance={self.distance}, height={self.height}, bearing="
                f"{self.bearing}): distance must be positive [m], all values finite"
            )
        if self.anchor not in ("object", "start"):
            raise PlanningError(f"Placement anchor={self.anchor!r}: choose 'object' or 'start'")

    def point(self) -> np.ndarray:
        """The object point (base frame [m]) the distance measures."""
        c, s = math.cos(self.bearing), math.sin(self.bearing)
        return np.array([self.distance * c, self.distance * s, self.height])

    def start_point(self, trajectory: np.ndarray) -> np.ndarray:
        """The start point (base frame [m]) of ``trajectory`` (31, 3), interaction frame."""
        if self.anchor == "start":
            return self.point()
        depth = max(0.0, float(np.max(np.asarray(trajectory)[:, 0])))
        c, s = math.cos(self.bearing), math.sin(self.bearing)
        return self.point() - depth * np.array([c, s, 0.0])


@dataclass(frozen=True)
class PlanOptions:
    """How to plan.

    ``points``: 32, 16, 8 or 4 interaction points (uniform samples of the 32). ``speed`` in
    (0, 1] scales the velocity and acceleration limits. ``rate_hz`` [Hz] samples the timed
    trajectory. ``approach``: start from a pre-grasp pose backed off along the approach.
    ``region_method``: "box" (centre of the box enclosing the heatmap above ``region_threshold``
    × max, the paper) or "peak". ``grasp_overrides``: preset fields by motion name, or a TOML
    path. ``ik`` / ``timing``: the stages' own options.
    """

    points: int = 32
    speed: float = 1.0
    rate_hz: float = 100.0
    approach: bool = True
    region_method: str = "box"
    region_threshold: float = 0.5
    grasp_overrides: Any = None
    ik: IkOptions = field(default_factory=IkOptions)
    timing: TimingOptions | None = None

    def __post_init__(self) -> None:
        if self.points not in POINT_COUNTS:
            raise PlanningError(f"points={self.points!r}: choose one of 32, 16, 8, 4")
        if not (0 < self.speed <= 1):
            raise PlanningError(f"speed={self.speed!r}: must lie in (0, 1]")
        if not (self.rate_hz > 0):
            raise PlanningError(f"rate_hz={self.rate_hz!r}: must be positive [Hz]")

    def timing_options(self) -> TimingOptions:
        if self.timing is not None:
            return self.timing
        return TimingOptions(speed=self.speed, rate_hz=self.rate_hz)

    def to_json(self) -> dict:
        return {
            "points": self.points,
            "speed": self.speed,
            "rate_hz": self.rate_hz,
            "approach": self.approach,
            "region_method": self.region_method,
            "region_threshold": self.region_threshold,
            "ik": _plain(self.ik),
        }


def _plain(obj: Any) -> Any:
    try:
        d = asdict(obj)
    except TypeError:
        return repr(obj)
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}


@dataclass(frozen=True, eq=False)
class Plan:
    """Everything a planned interaction produced, on one robot.

    Frames: positions in the robot base (URDF root) frame [m]. ``start`` is the interaction's
    start point; ``bearing`` [rad] the object's bearing (the interaction frame's x);
    ``path`` the Cartesian waypoints; ``joint_path`` the IK result with per-waypoint
    diagnostics; ``trajectory`` the timed trajectory of the reached part (None when fewer than
    two waypoints were reached); ``failure`` None or (waypoint index, reason, detail).
    ``timing_ms`` [ms] per stage.
    """

    robot: Robot
    prediction: Prediction
    options: PlanOptions
    preset: GraspPreset
    start: np.ndarray
    bearing: float
    path: CartesianPath
    joint_path: JointPath
    trajectory: Trajectory | None
    object: ObjectSolid
    timing_ms: dict
    start_pixel: np.ndarray | None = None

    @property
    def command(self) -> Command:
        return self.prediction.command

    @property
    def fraction(self) -> float:
        return float(self.joint_path.fraction)

    @property
    def success(self) -> bool:
        return bool(self.joint_path.success and self.trajectory is not None)

    @property
    def failure(self) -> dict | None:
        jp = self.joint_path
        if jp.success and self.trajectory is not None:
            return None
        if not jp.success:
            return {
                "waypoint": int(jp.first_failure),
                "reason": str(jp.failure_reason),
                "detail": jp.failure_detail,
            }
        return {"waypoint": -1, "reason": "timing", "detail": "no trajectory could be timed"}

    def to_json(self) -> dict:
        """The ``plan.json`` form (schema ``irmt.plan/1``, docs/plan-format.md)."""
        r = self.robot
        lo, hi = r.angle_limits()
        jp = self.joint_path
        pos = self.path.positions()
        quat = _settled_quaternions(self)
        waypoints = [
            {
                "position": pos[i].tolist(),
                "quaternion": quat[i].tolist(),
                "label": self.path.labels[i],
                "index": int(self.path.interaction_indices[i]),
            }
            for i in range(len(pos))
        ]
        diagnostics = [
            {
                "reached": bool(jp.reached[i]),
                "position_error": _f(jp.position_error[i]),
                "orientation_error": _f(jp.orientation_error[i]),
                "manipulability": _f(jp.manipulability[i]),
                "joint_margin": _f(jp.joint_margin[i]),
            }
            for i in range(len(pos))
        ]
        q_wp = [r.angles(q).tolist() for q, ok in zip(jp.q, jp.reached, strict=True) if ok]
        traj = None
        if self.trajectory is not None:
            t = self.trajectory
            traj = {
                "t": t.t.tolist(),
                "q": t.positions_nv().tolist(),
                "qd": t.qd.tolist(),
                "qdd": t.qdd.tolist(),
            }
        return {
            "schema": PLAN_SCHEMA,
            "success": self.success,
            "fraction": self.fraction,
            "failure": self.failure,
            "robot": r.name,
            "urdf": r.urdf_path,
            "package_dirs": list(r.package_dirs),
            "tool_frame": r.tool_frame,
            "joint_names": list(r.joint_names),
            "command": self.command.to_json(),
            "points": self.options.points,
            "start_point": self.start.tolist(),
            "start_pixel": None if self.start_pixel is None else self.start_pixel.tolist(),
            "bearing": float(self.bearing),
            "object": self.object.to_json(),
            "waypoints": waypoints,
            "diagnostics": diagnostics,
            "q_waypoints": q_wp,
            "trajectory": traj,
            "limits": {
                "q_min": [_f(v) for v in lo],
                "q_max": [_f(v) for v in hi],
                "v_max": r.v_max.tolist(),
                "a_max": r.a_max.tolist(),
            },
            "prediction": self.prediction.to_json(),
            "timing_ms": dict(self.timing_ms),
            "options": self.options.to_json(),
        }


def _f(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _settled_quaternions(plan: Plan) -> np.ndarray:
    """The tool orientation per waypoint: the target's, or where the preset leaves an axis
    free, the one the solver settled on (``JointPath.tool_poses``, FK at the reached
    configuration)."""
    quat = plan.path.quaternions_xyzw().copy()
    if not np.any(plan.path.free_axes):
        return quat
    import pinocchio as pin

    jp = plan.joint_path
    for i, ok in enumerate(jp.reached):
        if ok:
            quat[i] = pin.Quaternion(jp.tool_poses[i].rotation).coeffs()
    return quat


def _start_from_scene(
    scene: Scene, prediction: Prediction, options: PlanOptions
) -> tuple[np.ndarray, np.ndarray | None, Prediction]:
    """The start point, its pixel, and the prediction with the crop it was read through."""
    if prediction.heatmap is None:
        if scene.object_point is None:
            raise PlanningError(
                "the prediction has no heatmap and the scene no object_point: nothing says where"
                " the interaction starts; give a prediction with a heatmap, or a Placement"
            )
        return np.asarray(scene.object_point, float), None, prediction
    size = (scene.intrinsics.width, scene.intrinsics.height)
    if prediction.crop_box is None and scene.object_box is not None:
        # A heatmap over the object (template or model) covers the square crop of Section VI.E.
        crop = square_crop(scene.object_box, size)
        prediction = replace(
            prediction, crop_box=tuple(float(v) for v in crop.xyxy), image_size=size
        )
    found = locate_start(
        scene,
        prediction.heatmap,
        prediction.crop_box,
        method=options.region_method,
        threshold=options.region_threshold,
    )
    return found.position, found.pixel, prediction


def plan_interaction(
    robot: Robot,
    prediction: Prediction,
    scene: Scene | Placement | None = None,
    options: PlanOptions | None = None,
    *,
    rng: np.random.Generator | None = None,
) -> Plan:
    """Plan ``prediction`` on ``robot``: start point, grasp, waypoints, IK, TOPP-RA.

    ``scene``: a camera :class:`Scene` (the region centre is deprojected through it), or a
    :class:`Placement` (the start point is stated), default ``Placement()`` (60 cm ahead).
    Raises :class:`PlanningError` subclasses for bad input (no depth at the region, a preset
    that does not exist, limits that make TOPP-RA infeasible); an unreachable waypoint is not
    an error but a plan with ``success`` False.
    """
    options = options or PlanOptions()
    scene = scene if scene is not None else Placement()
    timings: dict[str, float] = {}
    ensure_toppra()  # its first import would count as TOPP-RA time
    t0 = time.perf_counter()
    pixel = None
    if isinstance(scene, Placement):
        start = scene.start_point(prediction.trajectory)
        bearing = scene.bearing
    else:
        start, pixel, prediction = _start_from_scene(scene, prediction, options)
        bearing = math.atan2(start[1], start[0])
    presets = grasp_presets(options.grasp_overrides)
    motion = prediction.command.motion
    if motion not in presets:
        raise PlanningError(f"no grasp preset for motion {motion!r}; add one with grasp_overrides")
    preset = presets[motion]
    path = build_waypoints(
        start,
        prediction,
        preset,
        robot.approach_axis,
        robot.closing_axis,
        bearing=bearing,
        points=options.points,
        approach=options.approach,
    )
    t1 = time.perf_counter()
    joint_path = solve_path(robot, path, options.ik, rng=rng)
    t2 = time.perf_counter()
    trajectory = None
    if joint_path.reached_count >= 2:
        trajectory = time_parameterize(robot, joint_path, options.timing_options())
    t3 = time.perf_counter()
    timings.update(
        waypoints=1e3 * (t1 - t0), ik=1e3 * (t2 - t1), toppra=1e3 * (t3 - t2), total=1e3 * (t3 - t0)
    )
    return Plan(
        robot=robot,
        prediction=prediction,
        options=options,
        preset=preset,
        start=np.asarray(start, float),
        bearing=float(bearing),
        path=path,
        joint_path=joint_path,
        trajectory=trajectory,
        object=object_solid(prediction.command.object, start, bearing),
        timing_ms=timings,
        start_pixel=pixel,
    )
