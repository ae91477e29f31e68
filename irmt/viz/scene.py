"""A Meshcat scene of one plan: the robot, the object, the start point, the waypoints, the
target frames, the executed tool path and the failure, under one node.

Everything is drawn in the robot's base frame (the URDF root frame) [m], under the node
``/meshcat/<root>``; that node's transform places the whole plan in the scene (an ``offset``
for side-by-side comparison). Nodes, relative to the root:

- ``robot/visuals/<geometry>``: the arm (Pinocchio's ``MeshcatVisualizer`` node names), its
  visual meshes, or the collision geometry, or simple link shapes (see
  :func:`irmt.viz.planio.load_plan_robot`); the finger links move with a phased plan's
  gripper command (:mod:`irmt.viz.gripper`: closing over the grasp dwell, opening over
  the release);
- ``fixture/<body>/<shape>``: the plan's fixture (cabinet and drawer, cupboard and door, cup,
  ...: :mod:`irmt.viz.fixture`), its articulation animated with the hand; a plan without
  one shows ``object``, its simple solid (translucent box or cylinder); ``image``
  the object image on an upright plane above its far edge, facing the robot, when one is given;
- ``start``: the interaction's start point (green sphere);
- ``waypoints/points/<i>``, ``waypoints/path``, ``waypoints/labels/<i>``: the planned Cartesian
  waypoints as numbered points (purple: pregrasp, blue: reached, grey: not reached) and a thin
  blue polyline;
- ``targets/<i>``: small triads (x red, y green, z blue) of the tool's target frame at a few
  waypoints;
- ``executed``: the tool path the timed trajectory executes (forward kinematics), orange;
- ``failure/marker``, ``failure/label``: the failing waypoint in red with its reason.

Colours are chosen so a gap between the blue plan and the orange execution shows.
"""

from __future__ import annotations

import io
import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from PIL import Image
from pinocchio.visualize.meshcat_visualizer import Plane  # meshcat-python has none

from irmt.viz.errors import PlanInputError
from irmt.viz.fixture import draw_fixture, fixture_frames, plan_fixture
from irmt.viz.geometry import link_origins, pose_matrix, scaled, translation
from irmt.viz.gripper import contact_closure, finger_rig, gripper_closure
from irmt.viz.meshes import DEFAULT_RESOLUTION, CompactMeshcatVisualizer, load_robot_meshes
from irmt.viz.obstacles import draw_obstacles, plan_obstacles
from irmt.viz.planio import Motion, ViewRobot, load_plan_robot, plan_motion, read_plan
from robots.reach import reach_bound

__all__ = [
    "COLORS",
    "PlanScene",
    "TextTexture",
    "add_plan",
    "executed_path",
    "label_scale",
    "text_sprite",
    "tube",
]

log = logging.getLogger(__name__)

COLORS = {
    "object": 0xB08850,
    "start": 0x22AA33,
    "pregrasp": 0x8844CC,
    "waypoint": 0x2266DD,
    "unreached": 0x999999,
    "planned": 0x2266DD,
    "executed": 0xFF8800,
    "failure": 0xDD1111,
}


class TextTexture(mg.Texture):
    """Meshcat's ``_text`` texture: ``text`` drawn on a 256 px canvas (black, auto-fitted)."""

    def __init__(self, text: str, font_size: int = 96, font_face: str = "sans-serif"):
        super().__init__()
        self.text, self.font_size, self.font_face = text, font_size, font_face

    def lower(self, object_data):
        return {
            "uuid": self.uuid,
            "type": "_text",
            "text": self.text,
            "font_size": self.font_size,
            "font_face": self.font_face,
        }


class _SpriteMaterial(mg.GenericMaterial):
    _type = "SpriteMaterial"


class _Sprite(mg.Object):
    _type = "Sprite"


def text_sprite(text: str, color: int = 0xFFFFFF) -> mg.Object:
    """A camera-facing label (1 m square before scaling: scale it with the node transform)."""
    material = _SpriteMaterial(
        color=color, map=TextTexture(text), transparent=True, depthTest=False
    )
    return _Sprite(mg.Box([0.01, 0.01, 0.01]), material)


def label_scale(text: str, height: float = 0.045) -> float:
    """The sprite scale [m] that draws ``text`` (auto-fitted across the sprite's width by
    :class:`TextTexture`) with letters about ``height`` [m] tall, whatever its length."""
    return max(0.3, 0.62 * height * max(len(text), 1))


def tube(points: np.ndarray, radius: float, sides: int = 8) -> mg.TriangularMeshGeometry | None:
    """A tube of ``radius`` [m] along a polyline (N, 3) [m], as one triangle mesh (None if the
    polyline has fewer than 2 distinct points)."""
    p = np.asarray(points, float)
    if len(p) > 1:
        keep = np.r_[True, np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-6]
        p = p[keep]
    if len(p) < 2:
        return None
    tangents = np.gradient(p, axis=0)
    tangents /= np.maximum(np.linalg.norm(tangents, axis=1, keepdims=True), 1e-12)
    ref = np.array([0.0, 0.0, 1.0])
    if abs(tangents[0] @ ref) > 0.9:
        ref = np.array([0.0, 1.0, 0.0])
    rings = []
    normal = np.cross(tangents[0], ref)
    normal /= np.linalg.norm(normal)
    angles = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    for k in range(len(p)):
        t = tangents[k]
        normal = normal - (normal @ t) * t  # parallel transport, near enough
        n = np.linalg.norm(normal)
        if n < 1e-9:
            normal = np.cross(t, ref)
            n = np.linalg.norm(normal)
        normal /= n
        binormal = np.cross(t, normal)
        rings.append(
            p[k] + radius * (np.outer(np.cos(angles), normal) + np.outer(np.sin(angles), binormal))
        )
    verts = np.vstack(rings)
    faces = []
    for k in range(len(p) - 1):
        a0, b0 = k * sides, (k + 1) * sides
        for s in range(sides):
            s1 = (s + 1) % sides
            faces.append([a0 + s, b0 + s, b0 + s1])
            faces.append([a0 + s, b0 + s1, a0 + s1])
    return mg.TriangularMeshGeometry(verts, np.asarray(faces))


def executed_path(robot, motion: Motion | None) -> np.ndarray:
    """Tool-frame origins (N, 3) [m, base frame] along the motion (forward kinematics)."""
    if motion is None:
        return np.zeros((0, 3))
    data = robot.new_data()
    return np.array(
        [robot.tool_pose(robot.configuration(a), data).translation for a in motion.angles]
    )


@dataclass(eq=False)
class PlanScene:
    """One plan drawn in a Meshcat scene.

    ``root``: the node holding everything (``/meshcat/<root>``); ``visualizer``: the Pinocchio
    visualizer of its robot (``visualizer.viewer`` is the meshcat ``Visualizer``); ``motion``:
    the resampled trajectory (None without one); ``q0``: the posture shown when not animating;
    ``bounds``: (2, 3) min / max corner [m] of what is drawn, in the root's frame; ``offset``:
    where the root is placed [m]; ``executed``: the executed tool path (N, 3) [m].
    """

    plan: dict[str, Any]
    root: str
    view_robot: ViewRobot
    visualizer: CompactMeshcatVisualizer
    motion: Motion | None
    q0: np.ndarray
    bounds: np.ndarray
    executed: np.ndarray
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    warnings: list[str] = field(default_factory=list)
    fixture: Any = None
    fixture_frames: list[dict[str, np.ndarray]] | None = None
    reach: float = 0.0
    fingers: Any = None
    closure: np.ndarray | None = None

    def finger_poses(self, q: np.ndarray, closure: float) -> dict[str, np.ndarray]:
        """Viewer node name -> 4x4 pose [m, root frame] of each moving finger geometry at
        configuration ``q`` (nq,) with the gripper at ``closure`` (0 open, 1 closed); empty
        without a :class:`~irmt.viz.gripper.FingerRig`."""
        rig = self.fingers
        if rig is None:
            return {}
        viz = self.visualizer
        data = self.robot.new_data()
        pin.forwardKinematics(self.robot.model, data, q)
        rel = rig.placements(closure)
        gm = viz.visual_model
        return {
            viz.getViewerNodeName(gm.geometryObjects[g], pin.GeometryType.VISUAL): (
                data.oMi[pj].homogeneous @ rel[k]
            )
            for k, (g, pj) in enumerate(zip(rig.geometry, rig.parent_joints, strict=True))
        }

    @property
    def robot(self):
        return self.view_robot.robot

    @property
    def world_bounds(self) -> np.ndarray:
        return self.bounds + self.offset[None, :]

    def place(self, offset: Sequence[float]) -> None:
        """Move the whole plan (robot, object, paths) to ``offset`` [m] in the scene."""
        self.offset = np.asarray(offset, float).reshape(3).copy()
        self.visualizer.viewer.set_transform(translation(self.offset))


def add_plan(
    vis: meshcat.Visualizer,
    plan: Any,
    *,
    root: str = "plan",
    view_robot: ViewRobot | None = None,
    image: np.ndarray | None = None,
    resolution: float = DEFAULT_RESOLUTION,
    fps: float = 30.0,
    triads: int = 4,
    label_every: int | None = None,
    fixture_q: Any = None,
    gripper: Any = None,
    phase_names: Sequence[str] | None = None,
) -> PlanScene:
    """Draw one plan into ``vis`` under ``/meshcat/<root>`` (see the module doc).

    ``plan``: a plan dict, a ``Plan`` or a path (:func:`read_plan`); ``view_robot``: its robot
    if already loaded; ``image``: the object image (H, W, 3) uint8, shown on a plane above the
    object; ``resolution`` [m]: mesh decimation grid; ``fps``: trajectory resampling rate;
    ``triads``: how many target frames to draw; ``label_every``: number every k-th waypoint
    (default: about five numbers along the path), plus the last. Without a trajectory the
    robot stands at its first reached waypoint's posture (or home) and nothing is executed.
    ``fixture_q``: the fixture's task-joint values per animation frame when known (a physics
    replay): (N,) on the resampled frames, ``(times [s], values)``, or a mapping joint name ->
    either (:func:`irmt.viz.fixture.fixture_frames`); default: derived from the tool path.
    ``gripper``: the gripper's closure (0 open, 1 closed) as ``(times [s], closure)`` when
    known (a physics replay), resampled onto the frames; default: from the plan's phases
    (:func:`irmt.viz.gripper.gripper_closure`; a plan without phases keeps the hand open).
    ``phase_names``: the names ``plan``'s phases may carry (default the plan's; a physics
    replay passes the simulator's, its settle included).
    """
    plan = read_plan(plan, phase_names=phase_names)
    vr = view_robot if view_robot is not None else load_plan_robot(plan)
    robot = vr.robot
    warn = list(vr.warnings)
    node = vis[root]
    viz, motion, q0 = _draw_robot(node, plan, vr, resolution, fps)
    pts = [link_origins(robot, motion, q0)]
    fixture = plan_fixture(plan)
    rig, closure = _fingers(plan, robot, viz, motion, gripper, fixture)
    pts += _draw_surroundings(node, plan, fixture, image)
    start = plan.get("start_point")
    positions = _draw_waypoints(node, plan, triads, label_every)
    if len(positions):
        pts.append(positions)
    executed = _draw_executed(node, robot, motion)
    frames = _fixture_frames(plan, robot, motion, fixture, fixture_q)
    if len(executed) > 1:
        pts.append(executed)
    failure = plan.get("failure")
    if failure:
        pts.append(_draw_failure(node, failure, positions, executed, start, robot, q0, warn))
    allp = np.vstack([p for p in pts if len(p)])
    bounds = np.array([allp.min(axis=0), allp.max(axis=0)])
    bounds[0, 2] = min(bounds[0, 2], 0.0)
    for w in warn[len(vr.warnings) :]:  # the robot's own were logged when it was loaded
        log.warning("%s: %s", plan.get("_origin", "plan"), w)
    scene = PlanScene(
        plan=plan,
        root=root,
        view_robot=vr,
        visualizer=viz,
        motion=motion,
        q0=q0,
        bounds=bounds,
        executed=executed,
        warnings=warn,
        fixture=fixture,
        fixture_frames=frames,
        reach=_reach(robot),
        fingers=rig,
        closure=closure,
    )
    if closure is not None and len(closure) and closure[0] != 0.0:
        for name, pose in scene.finger_poses(q0, float(closure[0])).items():
            viz.viewer[name].set_transform(pose)
    return scene


def _draw_executed(node, robot, motion) -> np.ndarray:
    """The tool's executed path (K, 3) [m], drawn under ``node`` as a tube when it has two
    points or more."""
    executed = executed_path(robot, motion)
    if len(executed) > 1:
        path = tube(executed, 0.004)
        if path is not None:
            node["executed"].set_object(path, mg.MeshPhongMaterial(color=COLORS["executed"]))
    return executed


def _draw_robot(node, plan: Mapping[str, Any], vr: ViewRobot, resolution: float, fps: float):
    """(visualizer, motion or None, q0): the robot's meshes under ``node``, shown at the
    trajectory's first posture, else the first joint waypoint, else home."""
    robot = vr.robot
    viz = load_robot_meshes(node, vr, resolution)
    motion = plan_motion(plan, fps=fps)
    if motion is not None:
        q0 = robot.configuration(motion.angles[0])
    elif plan.get("q_waypoints"):
        q0 = robot.configuration(np.asarray(plan["q_waypoints"][0], float))
    else:
        q0 = robot.q_home.copy()
    viz.display(q0)
    return viz, motion, q0


def _draw_surroundings(
    node, plan: Mapping[str, Any], fixture: Any, image: np.ndarray | None
) -> list[np.ndarray]:
    """The fixture (or the object's solid), its image, the obstacles and the start point;
    the points [m, base frame] each adds to the bounds."""
    pts = []
    obj = plan.get("object")
    if fixture is not None:
        pts.append(draw_fixture(node, fixture))
        if obj and image is not None:
            pts.append(_draw_object(node, obj, image, solid=False))
    elif obj:
        pts.append(_draw_object(node, obj, image))
    obstacles = plan_obstacles(plan)
    if obstacles:
        pts.append(draw_obstacles(node, obstacles))
    start = plan.get("start_point")
    if start is not None:
        node["start"].set_object(mg.Sphere(0.015), mg.MeshPhongMaterial(color=COLORS["start"]))
        node["start"].set_transform(translation(start))
        pts.append(np.asarray(start, float)[None, :])
    return pts


def _draw_waypoints(
    node, plan: Mapping[str, Any], triads: int, label_every: int | None
) -> np.ndarray:
    """The waypoints as numbered points, the planned polyline and the target triads; their
    positions (K, 3) [m, base frame]."""
    wps = plan.get("waypoints") or []
    diags = plan.get("diagnostics") or []
    positions = np.array([w["position"] for w in wps], float).reshape(-1, 3)
    if len(positions):
        n = len(positions)
        every = label_every or max(1, int(np.ceil((n - 1) / 5)))
        for i, w in enumerate(wps):
            reached = diags[i].get("reached", True) if i < len(diags) else True
            label = w.get("label", "motion")
            color = (
                COLORS["unreached"]
                if not reached
                else COLORS["pregrasp"]
                if label == "pregrasp"
                else COLORS["waypoint"]
            )
            p = node["waypoints/points"][str(i)]
            p.set_object(mg.Sphere(0.007), mg.MeshPhongMaterial(color=color))
            p.set_transform(translation(positions[i]))
            if i % every == 0 or i == n - 1:
                lab = node["waypoints/labels"][str(i)]
                lab.set_object(text_sprite(str(i)))
                # The pregrasp's number goes below its point, clear of the motion's numbers.
                dz = -0.025 if w.get("label") == "pregrasp" else 0.025
                lab.set_transform(scaled(translation(positions[i] + np.array([0, 0, dz])), 0.06))
        line = tube(positions, 0.0025)
        if line is not None:
            node["waypoints/path"].set_object(
                line, mg.MeshPhongMaterial(color=COLORS["planned"], opacity=0.8)
            )
        for i in _triad_indices(wps, triads):
            w = wps[i]
            _draw_triad(node["targets"][str(i)], pose_matrix(w["position"], w.get("quaternion")))
    return positions


def _fixture_frames(
    plan: Mapping[str, Any], robot, motion: Motion | None, fixture: Any, fixture_q: Any
) -> list[dict[str, np.ndarray]] | None:
    """The fixture's body poses per motion frame (:func:`irmt.viz.fixture.fixture_frames`),
    None without a fixture or a motion; raises :class:`PlanInputError` naming the plan."""
    if fixture is None or motion is None:
        return None
    data = robot.new_data()
    tool = [robot.tool_pose(robot.configuration(a), data).homogeneous for a in motion.angles]
    try:
        return fixture_frames(fixture, tool, times=motion.t, fixture_q=fixture_q)
    except ValueError as exc:
        raise PlanInputError(f"{plan.get('_origin', 'plan')}: {exc}") from exc


def _draw_failure(
    node,
    failure: Mapping[str, Any],
    positions: np.ndarray,
    executed: np.ndarray,
    start: Any,
    robot,
    q0: np.ndarray,
    warn: list[str],
) -> np.ndarray:
    """The failing waypoint (else the path's end, else the start) in red with its reason;
    the marker's point (1, 3) [m, base frame]. A failure index that is no waypoint warns."""
    k = failure.get("waypoint")
    reason = str(failure.get("reason", "failed"))
    if isinstance(k, int) and 0 <= k < len(positions):
        at = positions[k]
    elif len(executed):
        at = executed[-1]
        warn.append(f"failure waypoint {k!r} is not a waypoint index; marked at the path end")
    else:
        at = np.asarray(start if start is not None else robot.tool_pose(q0).translation)
    node["failure/marker"].set_object(
        mg.Sphere(0.018), mg.MeshPhongMaterial(color=COLORS["failure"], opacity=0.85)
    )
    node["failure/marker"].set_transform(translation(at))
    text = f"{k}: {reason}" if isinstance(k, int) else reason
    node["failure/label"].set_object(text_sprite(text, color=0xFFFFFF))
    node["failure/label"].set_transform(scaled(translation(at + np.array([0.0, 0.0, 0.06])), 0.3))
    return at[None, :]


def _fingers(plan, robot, viz, motion: Motion | None, gripper: Any, fixture: Any = None):
    """The finger rig of the drawn geometry and the closure per motion frame (or Nones).
    Derived from the phases, the closure stops where the fingers touch the fixture's
    grasped part (:func:`irmt.viz.gripper.contact_closure`); a given one is used as is."""
    if motion is None:
        return None, None
    if gripper is not None:
        times, values = (np.asarray(v, float).reshape(-1) for v in gripper)
        if len(times) != len(values) or not len(times):
            raise PlanInputError(
                f"{plan.get('_origin', 'plan')}: gripper closure has {len(values)} values for"
                f" {len(times)} times; give one closure in [0, 1] per time [s]"
            )
        closure = np.clip(np.interp(motion.t, times, values), 0.0, 1.0)
    else:
        closure = gripper_closure(plan, motion.t)
    if closure is None:
        return None, None
    rig = finger_rig(robot, viz.visual_model)
    if rig is None:
        return None, None
    if gripper is None and fixture is not None and np.any(closure > 0):
        stop = _grip_stop(robot, motion, closure, fixture)
        closure = closure * stop
    return rig, closure


def _grip_stop(robot, motion: Motion, closure: np.ndarray, fixture: Any) -> float:
    """The closure at which the fingers touch the grasped part, the arm where it closes."""
    collision = robot.collision_model
    rig = finger_rig(robot, collision) if collision is not None else None
    if rig is None or fixture.grasp is None or fixture.grasp.kind == "none":
        return 1.0
    grasped = fixture.grasp.body
    held = [(sh, pose) for b, sh, pose in fixture.shapes() if sh.role == "handle"]
    if not held:  # a cup or a bottle: the fingers close on the body itself
        held = [(sh, pose) for b, sh, pose in fixture.shapes() if b.name == grasped]
    k = int(np.flatnonzero(closure > 0)[0])
    return contact_closure(rig, robot, robot.configuration(motion.angles[k]), held)


def _reach(robot) -> float:
    try:
        return float(reach_bound(robot)[1])
    except (AttributeError, IndexError, ValueError):  # a stand-in robot of a test
        return 0.0


def _triad_indices(wps: list, count: int) -> list[int]:
    """Pregrasp and grasp, then the rest of ``count`` spread over the motion to its end."""
    if count <= 0 or not wps:
        return []
    grasp = [i for i, w in enumerate(wps) if w.get("label") in ("pregrasp", "grasp")]
    first = grasp[-1] if grasp else 0
    extra = max(count - len(grasp), 1)
    rest = np.linspace(first, len(wps) - 1, extra + 1).round().astype(int)[1:].tolist()
    return sorted(set(grasp + rest) | ({0} if not grasp else set()))


def _draw_triad(node, pose: np.ndarray, length: float = 0.05, radius: float = 0.0025) -> None:
    node.set_transform(pose)
    # meshcat's Cylinder runs along y: rotate it onto each axis.
    rot = {
        "x": np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]], float),
        "y": np.eye(3),
        "z": np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float),
    }
    colors = {"x": 0xE02020, "y": 0x20B020, "z": 0x2040E0}
    for axis, r in rot.items():
        m = np.eye(4)
        m[:3, :3] = r
        m[:3, 3] = r @ np.array([0.0, length / 2, 0.0])
        node[axis].set_object(
            mg.Cylinder(length, radius), mg.MeshLambertMaterial(color=colors[axis])
        )
        node[axis].set_transform(m)


def _draw_object(
    node, obj: Mapping[str, Any], image: np.ndarray | None, solid: bool = True
) -> np.ndarray:
    kind = obj.get("kind", "box")
    pos = np.asarray(obj.get("position", (0, 0, 0)), float)
    size = np.asarray(obj.get("size", (0.1, 0.1, 0.1)), float)
    yaw = float(obj.get("yaw", 0.0))
    m = np.eye(4)
    m[:3, :3] = pin.rpy.rpyToMatrix(0.0, 0.0, yaw)
    m[:3, 3] = pos
    material = mg.MeshPhongMaterial(color=COLORS["object"], opacity=0.55)
    if kind == "cylinder":
        radius, height = float(size[0]), float(size[1])
        geom = mg.Cylinder(height, radius)
        inner = np.eye(4)
        inner[:3, :3] = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)
        half = np.array([radius, radius, height / 2])
    else:
        geom = mg.Box(size.tolist())
        inner = np.eye(4)
        half = size / 2
    node["object"].set_transform(m)
    if solid:
        node["object/solid"].set_object(geom, material)
        node["object/solid"].set_transform(inner)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    world = (m[:3, :3] @ (corners * half).T).T + pos
    if image is not None:
        world = np.vstack([world, _draw_image(node, image, m, half)])
    return world


def _draw_image(node, image: np.ndarray, m: np.ndarray, half: np.ndarray) -> np.ndarray:
    """The object image on a vertical plane standing on the object's far top edge, facing
    the robot (seen over the object)."""
    img = np.asarray(image)
    if img.ndim not in (2, 3) or img.dtype != np.uint8:
        log.warning("object image ignored: expected an (H, W[, 3]) uint8 array, got %s", img.shape)
        return np.zeros((0, 3))
    pil = Image.fromarray(img)
    pil.thumbnail((256, 256))
    buf = io.BytesIO()
    pil.save(buf, format="PNG")
    w_px, h_px = pil.size
    width = max(2 * float(half[1]), 0.2)
    height = width * h_px / w_px
    texture = mg.ImageTexture(image=mg.PngImage(buf.getvalue()))
    plane = Plane(width, height)
    # The plane lies in its x-y plane facing +z: stand it up facing -x (towards the robot).
    pose = m.copy()
    stand = np.array([[0, 0, -1], [-1, 0, 0], [0, 1, 0]], float)
    pose[:3, :3] = m[:3, :3] @ stand
    pose[:3, 3] = m[:3, 3] + m[:3, :3] @ np.array([half[0] + 0.02, 0.0, half[2] + height / 2])
    node["image"].set_object(plane, mg.MeshBasicMaterial(map=texture))
    node["image"].set_transform(pose)
    c = np.array([[0, sx * width / 2, sz * height / 2] for sx in (-1, 1) for sz in (-1, 1)])
    return (pose[:3, :3] @ c[:, [1, 2, 0]].T).T + pose[:3, 3]
