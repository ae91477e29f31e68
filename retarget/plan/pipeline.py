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
from pathlib import Path
from typing import Any

import numpy as np

from predictor.command import Command
from predictor.prediction import MAX_TRAJECTORY_EXTENT, Prediction
from predictor.region import square_crop
from retarget.errors import PlanningError
from retarget.ik import IkOptions, JointPath, solve_path
from retarget.objects.solid import ObjectSolid, object_solid, solid_from_fixture
from retarget.path.grasp import GraspPreset, grasp_presets
from retarget.path.tolerance import PathQuality, PathTolerance, keep_on_path, path_quality
from retarget.path.waypoints import CartesianPath, build_waypoints
from retarget.place.scene import STANDARD_HEIGHT, Scene, locate_start
from retarget.plan.phases import CollisionReport, Phase, PhaseOptions, grasp_waypoint
from retarget.planfile.reader import PLAN_SCHEMA
from retarget.timing.toppra import (
    TimingOptions,
    Trajectory,
    check_rate,
    ensure_toppra,
    time_parameterize,
)
from retarget.world.transit import Transit, TransitOptions
from robots import Robot

__all__ = ["PLAN_SCHEMA", "Placement", "Plan", "PlanOptions", "plan_interaction"]

log = logging.getLogger(__name__)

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
        from retarget.plan.validate import check_placement

        check_placement(self)  # types first: PlanningError naming the field
        vals = (self.distance, self.height, self.bearing)
        if not all(math.isfinite(v) for v in vals) or self.distance <= 0:
            raise PlanningError(
                f"Placement(distance={self.distance}, height={self.height}, bearing="
                f"{self.bearing}): distance must be positive [m], all values finite"
            )
        if max(self.distance, abs(self.height)) > MAX_TRAJECTORY_EXTENT:
            raise PlanningError(
                f"Placement(distance={self.distance:g}, height={self.height:g}): more than"
                f" {MAX_TRAJECTORY_EXTENT:g} m from the base, out of any arm's reach (a"
                " placement that far broke the IK's arithmetic): check the units, metres"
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
    path. ``ik`` / ``timing``: the stages' own options. ``path_tolerance``: how far the tool
    may leave the straight segments between waypoints (default 2 mm, 2°; the joint path is
    densified to keep it, a plan that cannot says so with failure reason "path_tolerance"),
    None: neither densified nor measured. ``jerk_limit``: a jerk-bounded trajectory (the
    robot's ``jerk_limits()``) instead of TOPP-RA's piecewise-constant accelerations.
    ``collisions``: check the arm against itself and its world (the fixture, its support, the
    scene's obstacles) along every motion, no arm point moving more than 5 mm between checks
    (a contact makes failure reason "collision"). ``transit`` / ``phases``: how the transit
    from a start posture is searched and how the phased plan dwells and retreats (used when
    ``plan_interaction`` gets ``start_q``). ``fixture_overrides``: fixture sizes (a mapping or
    a TOML path, :func:`retarget.objects.build_fixture`).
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
    path_tolerance: PathTolerance | None = field(default_factory=PathTolerance)
    jerk_limit: bool = False
    collisions: bool = True
    transit: TransitOptions = field(default_factory=TransitOptions)
    phases: PhaseOptions = field(default_factory=PhaseOptions)
    fixture_overrides: Any = None

    def __post_init__(self) -> None:
        from retarget.plan.validate import check_plan_options

        check_plan_options(self)  # types first: PlanningError naming the field
        if self.points not in POINT_COUNTS:
            raise PlanningError(f"points={self.points!r}: choose one of 32, 16, 8, 4")
        if not (0 < self.speed <= 1):
            raise PlanningError(f"speed={self.speed!r}: must lie in (0, 1]")
        check_rate(self.rate_hz, "rate_hz")
        if self.path_tolerance is not None and not isinstance(self.path_tolerance, PathTolerance):
            raise PlanningError(
                f"path_tolerance={self.path_tolerance!r}: give a PathTolerance or None"
            )
        if not isinstance(self.jerk_limit, bool):
            raise PlanningError(f"jerk_limit={self.jerk_limit!r}: give True or False")
        if not isinstance(self.collisions, bool):
            raise PlanningError(f"collisions={self.collisions!r}: give True or False")
        if not isinstance(self.transit, TransitOptions):
            raise PlanningError(
                f"transit={self.transit!r}: give a retarget.world.transit.TransitOptions"
            )
        if not isinstance(self.phases, PhaseOptions):
            raise PlanningError(f"phases={self.phases!r}: give a retarget.plan.phases.PhaseOptions")

    def timing_options(self) -> TimingOptions:
        if self.timing is not None:
            return self.timing
        # Built once per options (a plan asks for it at every stage; it validates each time).
        made = self.__dict__.get("_timing_made")
        if made is None:
            made = TimingOptions(speed=self.speed, rate_hz=self.rate_hz, jerk_limit=self.jerk_limit)
            object.__setattr__(self, "_timing_made", made)
        return made

    def to_json(self) -> dict:
        return {
            "points": self.points,
            "speed": self.speed,
            "rate_hz": self.rate_hz,
            "approach": self.approach,
            "region_method": self.region_method,
            "region_threshold": self.region_threshold,
            "ik": _plain(self.ik),
            "path_tolerance": None if self.path_tolerance is None else _plain(self.path_tolerance),
            "jerk_limit": self.jerk_limit,
            "collisions": self.collisions,
            "transit": _plain(self.transit),
            "phases": _plain(self.phases),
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
    ``timing_ms`` [ms] per stage. ``quality``: the tool's deviation from its path, the
    smallest joint margin and the acceleration profile (None when not measured).

    The world (issue 11): ``fixture`` the object's :class:`retarget.objects.Fixture`;
    ``collision`` the check of the motions against it (None: not checked); ``transit`` the
    motion from the start posture (None: planned without ``start_q``); ``phases`` the labelled
    stretches of ``trajectory`` (None: the unphased approach + interaction of old);
    ``notes`` what was left out and why; ``obstacles`` the
    :class:`retarget.world.Obstacle` s of the plan's world (the scene's and the caller's,
    base frame; checked against unless ``options.collisions`` is off and there is no start
    posture), so that plan.json describes the whole world.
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
    quality: PathQuality | None = None
    fixture: Any = None
    collision: CollisionReport | None = None
    transit: Transit | None = None
    phases: tuple[Phase, ...] | None = None
    notes: tuple[str, ...] = ()
    obstacles: tuple[Any, ...] = ()

    @property
    def command(self) -> Command:
        return self.prediction.command

    @property
    def fraction(self) -> float:
        return float(self.joint_path.fraction)

    @property
    def success(self) -> bool:
        ok = self.quality is None or self.quality.ok
        if self.collision is not None and self.collision.hit is not None:
            ok = False
        if self.transit is not None and not self.transit.success:
            ok = False
        return bool(self.joint_path.success and self.trajectory is not None and ok)

    @property
    def failure(self) -> dict | None:
        jp = self.joint_path
        if self.success:
            return None
        if not jp.success:
            return {
                "waypoint": int(jp.first_failure),
                "reason": str(jp.failure_reason),
                "detail": jp.failure_detail,
            }
        if self.collision is not None and self.collision.hit is not None:
            h = self.collision.hit
            a, b = h["bodies"]
            return {
                "waypoint": int(h["waypoint"]),
                "reason": "collision",
                "detail": f"{a} / {b} in contact ({h['phase']})",
                "bodies": [a, b],
                "phase": h["phase"],
            }
        if self.transit is not None and not self.transit.success:
            return {
                "waypoint": 0,
                "reason": str(self.transit.reason),
                "detail": self.transit.detail,
                "phase": "transit",
            }
        if self.trajectory is None:
            return {"waypoint": -1, "reason": "timing", "detail": "no trajectory could be timed"}
        return self.quality.failure()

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
            if self.phases:
                traj.update(_phase_columns(self.phases, len(t)))
        return {
            "schema": PLAN_SCHEMA,
            "success": self.success,
            "fraction": self.fraction,
            "failure": self.failure,
            "robot": r.name,
            "urdf": r.urdf_path,
            **_portable_urdf(r),
            "package_dirs": list(r.package_dirs),
            "tool_frame": r.tool_frame,
            "joint_names": list(r.joint_names),
            "command": self.command.to_json(),
            "points": self.options.points,
            "start_point": self.start.tolist(),
            "grasp_depth": grasp_depth(self.robot),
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
            **({} if self.quality is None else self.quality.to_json()),
            **self._world_json(),
        }

    def _world_json(self) -> dict:
        """The issue-11 entries of plan.json: fixture, collision check, transit, phases, notes
        and the obstacles (each as the obstacle files write it: ``obstacles_from_json`` reads
        them back)."""
        return {
            "fixture": None if self.fixture is None else self.fixture.to_json(),
            "collision_check": None if self.collision is None else self.collision.to_json(),
            "transit": None if self.transit is None else self.transit.to_json(),
            "phases": None if self.phases is None else [p.to_json() for p in self.phases],
            "notes": list(self.notes),
            "obstacles": [_portable_obstacle(o) for o in self.obstacles],
        }


def _portable_obstacle(obstacle: Any) -> dict:
    """An obstacle's JSON with its mesh file, if any, as an absolute path (plan.json is read
    from other folders: the viewer, the simulator)."""
    d = obstacle.to_json()
    if d.get("mesh"):
        d["mesh"] = str(Path(d["mesh"]).resolve())
    return d


def _phase_columns(phases: tuple[Phase, ...], n: int) -> dict:
    """Per trajectory sample, its phase name and the gripper command (1 close, 0 open)."""
    label = [""] * n
    grip = [0.0] * n
    for p in phases:
        for k in range(p.start, min(p.end, n - 1) + 1):
            label[k] = p.name
            grip[k] = 1.0 if p.gripper == "close" else 0.0
    return {"phase": label, "gripper": grip}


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
    start_q: Any = None,
    obstacles: Any = (),
) -> Plan:
    """Plan ``prediction`` on ``robot``: start point, grasp, waypoints, IK, TOPP-RA.

    The world: the object's fixture, its support and the ``obstacles`` (a sequence of
    :class:`retarget.world.Obstacle`, added to the scene's own) are checked against the arm
    along the motions (``options.collisions``). ``start_q``: the arm's current posture
    ("home", a JSON file path, joint values or ``{joint: value}``; see
    :func:`retarget.world.transit.parse_start_q`); given, the plan is phased — transit from it to
    the pregrasp (straight, else RRT-Connect), approach, grasp, interaction, release,
    retreat — and a bad posture raises :class:`retarget.world.transit.StartPostureError`. None: the
    approach and interaction only, as before.

    ``scene``: a camera :class:`Scene` (the region centre is deprojected through it), or a
    :class:`Placement` (the start point is stated), default ``Placement()`` (60 cm ahead).
    Raises :class:`PlanningError` subclasses for bad input (no depth at the region, a preset
    that does not exist, limits that make TOPP-RA infeasible); an unreachable waypoint is not
    an error but a plan with ``success`` False.
    """
    from retarget.plan.validate import check_plan_inputs

    check_plan_inputs(robot, prediction, scene, options)  # types; a trajectory beyond reach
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
    depth = grasp_depth(robot)
    if depth:
        path = insert_tool(path, robot.approach_axis, depth)
    t1 = time.perf_counter()
    q_start = None
    if start_q is not None:  # the posture the arm is in: the IK tries it first
        from retarget.world.transit import check_start, parse_start_q

        q_start = parse_start_q(robot, start_q)
        check_start(robot, None, q_start)  # the limits now; contacts once the world is built
    joint_path = solve_path(robot, path, options.ik, rng=rng, q_start=q_start)
    path, joint_path = _approach_along_tool(robot, path, joint_path, options.ik, rng, depth)
    t2 = time.perf_counter()
    trajectory = quality = on_path = None
    phased = q_start is not None
    if joint_path.reached_count >= 2 and options.path_tolerance is not None:
        # Phased: the arm stops at the grasp, so the approach and the interaction are two
        # curves, kept on their path and timed apart, and measured once joined with the rest.
        on_path = keep_on_path(
            robot,
            path,
            joint_path,
            options.timing_options(),
            options.path_tolerance,
            options.ik,
            split_at=grasp_waypoint(path.labels) if phased else None,
            measure=not phased,
        )
        joint_path, quality = on_path.joint_path, on_path.quality
        # Phased: the phases replace the approach + interaction join (built only without them).
        trajectory = None if phased else on_path.trajectory
    elif joint_path.reached_count >= 2:
        trajectory = time_parameterize(robot, joint_path, options.timing_options())
    t3 = time.perf_counter()
    world_out = _plan_world(
        robot,
        prediction,
        scene,
        options,
        start,
        bearing,
        path,
        joint_path,
        obstacles,
        q_start,
        None if on_path is None else on_path.pieces,
    )
    if world_out.get("trajectory") is not None:
        trajectory = world_out["trajectory"]
    elif trajectory is None and on_path is not None:
        trajectory = on_path.trajectory
    if on_path is not None and quality is None and trajectory is not None:
        quality = path_quality(
            robot,
            path,
            trajectory,
            options.path_tolerance,
            options.timing_options(),
            options.ik,
            on_path.rows_added,
            on_path.jerk_note,
        )
    t4 = time.perf_counter()
    timings.update(
        waypoints=1e3 * (t1 - t0),
        ik=1e3 * (t2 - t1),
        toppra=1e3 * (t3 - t2) + world_out.get("phase_ms", 0.0),
        collision=world_out.get("collision_ms", 0.0),
        transit=world_out.get("transit_ms", 0.0),
        total=1e3 * (t4 - t0),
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
        object=(
            solid_from_fixture(world_out["fixture"], bearing)
            if world_out.get("fixture") is not None
            else object_solid(prediction.command.object, start, bearing)
        ),
        timing_ms=timings,
        start_pixel=pixel,
        quality=quality,
        fixture=world_out.get("fixture"),
        collision=world_out.get("collision"),
        transit=world_out.get("transit"),
        phases=world_out.get("phases"),
        notes=tuple(world_out.get("notes", ())) + _motion_notes(prediction),
        obstacles=tuple(world_out.get("obstacles", ())),
    )


#: [m] A predicted motion that stays this near its start moves nothing.
STILL_MOTION = 1e-3


def _motion_notes(prediction: Prediction) -> tuple[str, ...]:
    """A note when the predicted motion barely leaves its start (a network's output that
    collapsed to zero plans as a success that does nothing)."""
    extent = float(np.linalg.norm(np.asarray(prediction.trajectory, float), axis=1).max())
    if extent >= STILL_MOTION:
        return ()
    return (
        f"the predicted motion stays within {1e3 * extent:.3g} mm of its start: the"
        " interaction moves nothing; check the prediction (irmt predict) or plan the motion"
        " template",
    )


def _plan_world(
    robot,
    prediction,
    scene,
    options,
    start,
    bearing,
    path,
    joint_path,
    obstacles,
    q_start,
    timed=None,
) -> dict:
    """The issue-11 stages after IK and timing: the fixture and collision world, the check
    along the motions, the transit from ``start_q`` and the phased trajectory."""
    from retarget.objects import build_fixture
    from retarget.plan.phases import build_phases, check_path_collisions
    from retarget.world import CollisionWorld
    from retarget.world.transit import check_start, plan_transit

    out: dict[str, Any] = {}
    cmd = prediction.command
    fx = build_fixture(
        cmd.object,
        cmd.motion,
        start,
        bearing,
        prediction.trajectory,
        overrides=options.fixture_overrides,
    )
    out["fixture"] = fx
    obs = tuple(getattr(scene, "obstacles", ()) or ()) + tuple(obstacles or ())
    out["obstacles"] = obs
    if not options.collisions and q_start is None:
        return out
    ta = time.perf_counter()
    world = CollisionWorld(robot, fx, obs)
    if q_start is not None:
        check_start(robot, world if options.collisions else None, q_start)
    report = None
    if options.collisions:
        report = check_path_collisions(world, joint_path, path.labels)
        out["collision"] = report
    tb = time.perf_counter()
    out["collision_ms"] = 1e3 * (tb - ta)
    if q_start is None or joint_path.reached_count < 1:
        return out
    if options.collisions:
        to = options.transit
        if to.limit_margin_fraction is None:  # the margin the rest of the plan keeps
            to = replace(to, limit_margin_fraction=options.ik.limit_margin_fraction)
        transit = plan_transit(world, q_start, joint_path.q[0], to)
    else:  # nothing is checked: the straight segment
        transit = Transit(q=np.array([q_start, joint_path.q[0]]), method="straight", success=True)
    out["transit"] = transit
    out["transit_ms"] = transit.planning_ms
    tc = time.perf_counter()
    if joint_path.success and transit.success and (report is None or report.hit is None):
        phased, notes = build_phases(
            robot,
            world if options.collisions else None,
            joint_path,
            path.labels,
            transit.q,
            options.timing_options(),
            options.phases,
            _pregrasp(path),
            options.ik,
            timed,
        )
        out["notes"] = notes
        out["trajectory"] = phased.trajectory
        out["phases"] = phased.phases
    out["phase_ms"] = 1e3 * (time.perf_counter() - tc)
    return out


def grasp_depth(robot: Robot) -> float:
    """[m] How far past the grasp feature's axis the tool point goes along its approach axis:
    ``Robot.grasp_depth`` (a built-in arm takes its ``grasp_depth`` from
    ``robots/arms.toml``; the Panda's is 5 mm, so a handle placed up to 1 cm too far still
    meets the finger pads rather than their tips)."""
    value = float(getattr(robot, "grasp_depth", 0.0))
    if not (math.isfinite(value) and abs(value) < 0.1):
        raise PlanningError(
            f"grasp_depth={value!r} of robot {robot.name!r}: give a depth [m] under 0.1 in size"
        )
    return value


def insert_tool(path: CartesianPath, approach_axis: Any, depth: float) -> CartesianPath:
    """``path`` with every tool pose moved ``depth`` [m] further along its own approach axis
    (``approach_axis``, tool frame): the tool point goes that far past the grasp feature,
    the pregrasp → grasp line and the motion unchanged otherwise."""
    import pinocchio as pin

    a = np.asarray(approach_axis, float)
    shift = pin.SE3(np.eye(3), depth * a / np.linalg.norm(a))
    return replace(path, poses=tuple(T * shift for T in path.poses))


#: [rad] Largest angle between the tool's settled approach axis at the grasp and the
#: pregrasp → grasp direction before the pregrasp is moved onto that axis (2°).
APPROACH_ALIGNMENT = math.radians(2.0)
#: Re-solves at most, each from the last settled turn.
_APPROACH_PASSES = 3


def _approach_along_tool(
    robot: Robot,
    path: CartesianPath,
    joint_path: JointPath,
    ik_options: IkOptions,
    rng: np.random.Generator | None,
    depth: float = 0.0,
) -> tuple[CartesianPath, JointPath]:
    """The approach along the tool's *settled* approach axis when the preset leaves a
    rotation free.

    The pregrasp sits back from the grasp along the preset's nominal approach. With a free
    axis that turns the approach axis (a cup's "normal": yaw about the vertical), the IK may
    settle the hand at the grasp turned away from that direction (Panda: 58°), and the
    pregrasp → grasp segment then runs sideways across the tool: open fingers sweep into the
    object instead of closing in around it. Here, when the settled approach axis at the grasp
    is more than :data:`APPROACH_ALIGNMENT` off the segment, the pregrasp is moved the same
    distance back along that axis (at the settled grasp orientation) and the path solved
    again from the grasp configuration; the new solution is kept when it reaches at least
    as far, else the first one is. A tool point ``depth`` [m] past the grasp feature
    (:func:`grasp_depth`) is kept that far along the settled axis (every pose moved by
    ``depth`` × the change of the axis). Paths without a free axis, a pregrasp or a reached
    grasp are returned as they are.
    """
    labels = path.labels
    if (
        not bool(np.any(path.free_axes))
        or len(labels) < 2
        or labels[0] != "pregrasp"
        or labels[1] != "grasp"
    ):
        return path, joint_path
    import pinocchio as pin

    p_grasp = np.asarray(path.poses[1].translation, float)
    dist = float(np.linalg.norm(p_grasp - path.poses[0].translation))
    applied = np.asarray(path.poses[1].rotation, float) @ np.asarray(robot.approach_axis, float)
    applied /= np.linalg.norm(applied)  # the axis along which the depth is applied now
    first = None
    for _ in range(_APPROACH_PASSES):  # the re-solve may settle a slightly different turn
        if dist <= 0.0 or not bool(joint_path.reached[1]):
            break
        settled = np.asarray(joint_path.tool_poses[1].rotation, float)
        axis = settled @ np.asarray(robot.approach_axis, float)
        axis /= np.linalg.norm(axis)
        off = p_grasp - np.asarray(path.poses[0].translation, float)
        angle = math.acos(float(np.clip(axis @ off / dist, -1.0, 1.0)))
        first = angle if first is None else first
        if angle <= APPROACH_ALIGNMENT:
            break
        shift = depth * (axis - applied)
        poses = [pin.SE3(T.rotation, T.translation + shift) for T in path.poses[1:]]
        grasp_at = poses[0].translation.copy()
        moved = replace(path, poses=(pin.SE3(settled, grasp_at - dist * axis), *poses))
        again = solve_path(robot, moved, ik_options, rng=rng, q_start=joint_path.q[1])
        if not (again.success or again.fraction > joint_path.fraction):
            break
        path, joint_path, p_grasp, applied = moved, again, grasp_at, axis
    if first is not None and first > APPROACH_ALIGNMENT:
        log.info(
            "approach along the tool's settled approach axis (it was %.1f° off the preset's)",
            math.degrees(first),
        )
    return path, joint_path


def _pregrasp(path: CartesianPath) -> float:
    """The pregrasp distance [m] of a path (its first two poses apart), 0 without one."""
    labels = list(path.labels)
    if "pregrasp" not in labels or "grasp" not in labels:
        return 0.0
    p = path.positions()
    return float(np.linalg.norm(p[labels.index("grasp")] - p[labels.index("pregrasp")]))


def _portable_urdf(robot: Robot) -> dict[str, str | None]:
    """``urdf_ref`` (``builtin:<name>``, ``package://...`` or ``file://...``) and
    ``urdf_sha256`` of the robot's URDF, resolved on load (:func:`robots.reference.resolve_urdf`);
    both None when the file is gone."""
    from pathlib import Path

    from robots.reference import urdf_reference

    path = Path(robot.urdf_path)
    own = {str(p) for p in list(path.resolve().parents)[:3]}  # added by default, not packages
    dirs = [d for d in robot.package_dirs if str(Path(d).resolve()) not in own]
    try:
        ref = urdf_reference(path, builtin_name=robot.name, package_dirs=dirs)
    except OSError:
        log.debug("no URDF reference for %s (not readable)", path)
        return {"urdf_ref": None, "urdf_sha256": None}
    return {"urdf_ref": ref.uri, "urdf_sha256": ref.sha256}
