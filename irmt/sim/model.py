"""The MuJoCo model of one plan: the plan's URDF arm, compiled by MuJoCo, plus the fixture.

The robot: the URDF is read with the standard library, its ``<visual>`` elements dropped, every
collision mesh resolved (``package://``) and, when MuJoCo cannot read its format, converted with
trimesh into a cache (:mod:`irmt.sim.meshes`); MuJoCo's own URDF compiler builds the bodies
(``fusestatic`` off, so the tool frame stays a body of its own). Stated defaults (all in
:class:`SimOptions`): joint armature 0.1 kg m² and damping 1 N m s/rad on every arm joint
(URDF damping kept when larger), the URDF's position limits, torques capped at the URDF's
``effort``.

The controller: one MuJoCo *position actuator* per arm joint (kp, kv), with gravity
compensation of the arm's own bodies (MuJoCo's body ``gravcomp``). Why position actuators and
not a torque PD computed in Python: MuJoCo integrates the actuator's stiffness and damping
implicitly (``implicitfast``), so stiff gains stay stable at the 1 kHz step, the loop in Python
only writes set-points, and the torque stays within ``effort``. The gains put each joint's
closed loop at ``bandwidth_hz`` with damping ratio 1, from the joint-space inertia at the start
posture; the set-point carries ``q_ref + (kv / kp) q̇_ref`` so that the actuator's damping acts
on the velocity *error* (no lag along the path).

The gripper: the robot's joints beyond the arm's last joint that sit under the tool (Panda's
two finger slides) each get a position actuator whose force is capped at ``grip_force`` [N];
closing commands the joint's lower limit, so the fingers stop on the object and squeeze it, and
friction holds it. An arm with no such joints gets a weld equality between the tool body and the
grasped fixture body, switched on at the grasp and off at the release (grasp "attachment").

The fixture (:mod:`retarget.objects`): one MuJoCo body per fixture body, under a mount body
that carries the seeded pose perturbation; slides and hinges with the fixture's damping, dry
friction (``frictionloss``) and limits; free bodies with a free joint and their stated mass.
Contacts: every arm geom against every fixture geom (never arm against arm: the plan checked
self-collision; never the static carcass against the drawer or door it guides: the joint does);
free bodies also touch the static support.

The obstacles (plan.json ``obstacles``: the scene's and ``--obstacles``): one static body each,
``ob_<name>``, touching the arm and free bodies like the fixture; a mesh obstacle collides as
its convex hull (MuJoCo's mesh contact), at least as large as the mesh the planner checked.
"""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from irmt.sim.errors import MeshCompileError, SimError, SimInputError, SimUnavailableError
from irmt.sim.meshes import mujoco_mesh, resolve_mesh
from retarget.world.obstacles import Obstacle, ObstacleError
from robots.reference import urdf_sha256

__all__ = [
    "GEOM_ARM",
    "GEOM_FIXTURE",
    "GEOM_GRIPPER",
    "GEOM_HANDLE",
    "GEOM_OBSTACLE",
    "GEOM_OTHER",
    "OBSTACLE_PREFIX",
    "SimModel",
    "SimOptions",
    "build_model",
    "import_mujoco",
    "perturbation",
]

log = logging.getLogger(__name__)

# geom classes (SimModel.geom_class)
GEOM_OTHER, GEOM_ARM, GEOM_GRIPPER, GEOM_HANDLE, GEOM_FIXTURE, GEOM_OBSTACLE = 0, 1, 2, 3, 4, 5
OBSTACLE_PREFIX = "ob_"  # the MuJoCo bodies of the plan's obstacles: ob_<name>

_ARM_CONTYPE, _ARM_CONAFF = 2, 0
_FIX_CONTYPE, _FIX_CONAFF = 1, 2
_FREE_CONAFF = 3


def import_mujoco() -> Any:
    """The ``mujoco`` module, or :class:`SimUnavailableError` saying how to install it."""
    try:
        import mujoco
    except ImportError as exc:
        raise SimUnavailableError(
            f"MuJoCo is not installed ({exc}); install the extra: pip install -e '.[sim]'"
        ) from None
    return mujoco


@dataclass(frozen=True)
class SimOptions:
    """How to simulate a plan. Units: SI ([s], [m], [rad], [N], [N m]).

    Physics: ``timestep`` 1 ms (the controller runs every step: 1 kHz), ``integrator``
    "implicitfast", elliptic friction cones with ``impratio`` (stiffer friction, grasps that do
    not creep). Robot: ``armature`` [kg m²] and ``damping`` [N m s/rad] per arm joint,
    ``bandwidth_hz`` of the joint loops, ``grip_force`` [N] per finger, ``grip_speed`` [m/s]
    the fingers' set-point speed (Franka's hand: 0.1 m/s at most), ``finger_friction``.
    ``grasp``: "auto" (fingers when the URDF has them, else attachment), "fingers" or
    "attachment". Phases: ``grasp_dwell`` / ``release_dwell`` [s] (fingers close / open, arm
    still), ``ease`` [s] the slow-down into the grasp and out of it, ``retreat_distance`` [m]
    back along the approach in ``retreat_time`` [s]; ``settle`` [s] still at the start.
    Perturbation (the study's trials): ``object_offset`` (3,) [m] in the base frame,
    ``object_yaw`` [rad] about the fixture frame's vertical axis, ``friction_scale`` on every
    fixture friction (contact and joint dry friction). ``output_rate_hz``: the states written.
    ``max_speed`` [m/s | rad/s]: any body or joint faster than this is an instability.
    """

    timestep: float = 0.001
    integrator: str = "implicitfast"
    impratio: float = 10.0
    armature: float = 0.1
    damping: float = 1.0
    bandwidth_hz: float = 12.0
    grip_force: float = 70.0
    grip_speed: float = 0.1
    finger_friction: float = 1.0
    grasp: str = "auto"
    grasp_dwell: float = 0.4
    release_dwell: float = 0.3
    ease: float = 0.3
    retreat_distance: float = 0.06
    retreat_time: float = 0.6
    settle: float = 0.1
    object_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    object_yaw: float = 0.0
    friction_scale: float = 1.0
    output_rate_hz: float = 100.0
    max_speed: float = 50.0
    energy: bool = False

    def __post_init__(self) -> None:
        if not (0 < self.timestep <= 0.01):
            raise SimInputError(f"SimOptions.timestep={self.timestep}: choose (0, 0.01] [s]")
        if self.grasp not in ("auto", "fingers", "attachment"):
            raise SimInputError(
                f"SimOptions.grasp={self.grasp!r}: choose 'auto', 'fingers' or 'attachment'"
            )
        if self.integrator not in ("implicitfast", "implicit", "Euler", "RK4"):
            raise SimInputError(f"SimOptions.integrator={self.integrator!r}: a MuJoCo integrator")
        for name in (
            "bandwidth_hz",
            "grip_force",
            "grip_speed",
            "output_rate_hz",
            "friction_scale",
        ):
            if not (getattr(self, name) > 0):
                raise SimInputError(f"SimOptions.{name}={getattr(self, name)}: must be positive")
        if len(self.object_offset) != 3:
            raise SimInputError(
                f"SimOptions.object_offset={self.object_offset}: give (x, y, z) [m]"
            )

    def to_json(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["object_offset"] = [float(v) for v in self.object_offset]
        return d


def perturbation(pose: np.ndarray, offset: Sequence[float], yaw: float) -> np.ndarray:
    """(4, 4): the base-frame transform that turns the fixture by ``yaw`` [rad] about the
    vertical through its frame's origin, then shifts it by ``offset`` [m] (base frame)."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.eye(4)
    rot[:2, :2] = [[c, -s], [s, c]]
    o = np.asarray(pose, float)[:3, 3]
    to, back = np.eye(4), np.eye(4)
    to[:3, 3], back[:3, 3] = o + np.asarray(offset, float), -o
    return to @ rot @ back


@dataclass(eq=False)
class SimModel:
    """A compiled MuJoCo model and the indices the controller and the measures need.

    ``arm_qpos`` / ``arm_dof`` / ``arm_act``: per plan joint (plan order). ``finger_*``: the
    gripper's joints and actuators (empty for an attachment). ``kp`` / ``kv``: the arm gains.
    ``tool_body``: the plan's tool frame. ``weld``: the equality id of the attachment, or -1.
    ``fixture_qpos``: fixture joint name -> qpos address (a free body: its 7 coordinates start).
    ``geom_class``: per geom, one of the GEOM_* codes. ``mount``: the fixture's perturbation.
    """

    model: Any
    grasp: str
    joint_names: tuple[str, ...]
    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    arm_act: np.ndarray
    finger_qpos: np.ndarray
    finger_act: np.ndarray
    finger_open: np.ndarray
    finger_closed: np.ndarray
    kp: np.ndarray
    kv: np.ndarray
    tool_body: int
    weld: int
    fixture: Any
    fixture_bodies: dict[str, int]
    fixture_qpos: dict[str, int]
    fixture_joint_kind: dict[str, str]
    geom_class: np.ndarray
    robot_bodies: frozenset[int]
    mount: np.ndarray
    urdf: str
    notes: list[str] = field(default_factory=list)

    @property
    def nu_arm(self) -> int:
        return len(self.arm_act)


# --- the robot: URDF -> MuJoCo --------------------------------------------------------------


def _robot_xml(urdf: Path, package_dirs: Sequence[str]) -> tuple[str, dict[str, float], dict]:
    """The URDF as MuJoCo-ready text (no visuals, resolved collision meshes, compiler flags),
    the effort limit of every joint, and mesh file -> link name."""
    try:
        tree = ET.parse(urdf)
    except (OSError, ET.ParseError) as exc:
        raise SimInputError(
            f"URDF {urdf}: cannot read it ({exc}); re-plan with a valid URDF"
        ) from None
    root = tree.getroot()
    mesh_links: dict[str, str] = {}
    for link in root.findall("link"):
        name = link.get("name", "?")
        for vis in link.findall("visual"):
            link.remove(vis)
        for mesh in link.findall("collision/geometry/mesh"):
            src = resolve_mesh(mesh.get("filename", ""), urdf.parent, package_dirs, name)
            out = mujoco_mesh(src, name)
            mesh.set("filename", str(out))
            mesh_links[str(out)] = name
            mesh_links[out.name] = name
    effort: dict[str, float] = {}
    for joint in root.findall("joint"):
        lim = joint.find("limit")
        if lim is not None and lim.get("effort") is not None:
            effort[joint.get("name", "")] = float(lim.get("effort"))
    for old in root.findall("mujoco"):
        root.remove(old)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(
        mj,
        "compiler",
        discardvisual="true",
        fusestatic="false",
        strippath="false",
        balanceinertia="true",
        autolimits="true",
    )
    return ET.tostring(root, encoding="unicode"), effort, mesh_links


def _compile(spec: Any, mesh_links: Mapping[str, str]) -> Any:
    try:
        return spec.compile()
    except ValueError as exc:
        text = str(exc)
        for mesh, link in mesh_links.items():
            if Path(mesh).name in text:
                raise MeshCompileError(
                    f"mesh {mesh!r} of link {link!r}: MuJoCo cannot compile it ({text}); give the"
                    " link a closed STL or OBJ collision mesh",
                    mesh=mesh,
                    link=link,
                ) from None
        raise SimError(f"MuJoCo cannot compile the model ({text})") from None


def _subtree(model: Any, root: int) -> set[int]:
    out = {root}
    for b in range(root + 1, model.nbody):
        if model.body_parentid[b] in out:
            out.add(b)
    return out


# --- the fixture -> MuJoCo bodies ---------------------------------------------------------------


def _quat(rot: np.ndarray) -> np.ndarray:
    mujoco = import_mujoco()
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rot, float).ravel())
    return q


def _damping(current: Any, least: float) -> Any:
    """MuJoCo's joint damping (a scalar, or MuJoCo 4's (3,) polynomial): its linear term
    raised to at least ``least``."""
    arr = np.atleast_1d(np.asarray(current, float)).copy()
    arr[0] = max(float(arr[0]), least)
    return arr if np.ndim(current) else float(arr[0])


def _shape_volume(shape: Any) -> float:
    s = shape.size
    if shape.kind == "box":
        return float(s[0] * s[1] * s[2])
    if shape.kind == "cylinder":
        return float(math.pi * s[0] ** 2 * s[1])
    return float(4.0 / 3.0 * math.pi * s[0] ** 3)


def _primitive(geom: Any, kind: str, size: Sequence[float]) -> None:
    """Make ``geom`` a box (full sides [m]), cylinder (radius, length) or sphere (radius), in
    MuJoCo's half sizes."""
    mujoco = import_mujoco()
    if kind == "box":
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = np.asarray(size, float) / 2
    elif kind == "cylinder":
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = [float(size[0]), float(size[1]) / 2, 0.0]
    else:
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [float(size[0]), 0.0, 0.0]


def _add_fixture(spec: Any, fixture: Any, mount_pose: np.ndarray, opts: SimOptions) -> None:
    mujoco = import_mujoco()
    mount = spec.worldbody.add_body(name="fx_mount")
    mount.pos = mount_pose[:3, 3]
    mount.quat = _quat(mount_pose[:3, :3])
    zero = {name: 0.0 for name in fixture.joints}
    poses = fixture.body_poses(zero)
    handle_body = fixture.grasp.body
    elems = {"world": mount}
    bodies = list(fixture.bodies)
    if all(b.name != fixture.support.name for b in bodies):
        bodies.append(fixture.support)
    for b in bodies:
        parent_name = b.parent if b is not fixture.support else "world"
        parent_pose = np.eye(4) if parent_name == "world" else poses[parent_name]
        rel = np.linalg.inv(parent_pose) @ poses[b.name]
        holder = elems[parent_name]
        if b.joint.kind == "free" or b.role == "free":  # MuJoCo: free joints at the top level only
            rel = mount_pose @ poses[b.name]
            holder = spec.worldbody
        el = holder.add_body(name=f"fx_{b.name}")
        el.pos = rel[:3, 3]
        el.quat = _quat(rel[:3, :3])
        elems[b.name] = el
        j = b.joint
        if j.kind == "free" or b.role == "free":
            el.add_freejoint(name=f"fx_{j.name}")
        elif j.kind in ("prismatic", "revolute"):
            jt = el.add_joint(name=f"fx_{j.name}")
            jt.type = (
                mujoco.mjtJoint.mjJNT_SLIDE
                if j.kind == "prismatic"
                else mujoco.mjtJoint.mjJNT_HINGE
            )
            jt.axis = np.asarray(j.axis, float)
            jt.range = [float(j.lower), float(j.upper)]
            jt.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            jt.damping = _damping(jt.damping, float(j.damping))
            jt.frictionloss = float(j.frictionloss) * opts.friction_scale
            jt.armature = 0.01
        vol = sum(_shape_volume(s) for s in b.shapes) or 1.0
        free = b.role == "free" or j.kind == "free"
        for s in b.shapes:
            g = el.add_geom(name=f"fx_{b.name}__{s.name}")
            _primitive(g, s.kind if s.kind in ("box", "cylinder") else "sphere", s.size)
            g.pos = np.asarray(s.origin)[:3, 3]
            g.quat = _quat(np.asarray(s.origin)[:3, :3])
            g.friction = [float(b.friction) * opts.friction_scale, 0.005, 0.0001]
            g.contype = _FIX_CONTYPE
            g.conaffinity = _FREE_CONAFF if free else _FIX_CONAFF
            g.condim = 4 if (free or b.name == handle_body) else 3
            if b.role != "static" or free:
                g.mass = max(float(b.mass), 1e-3) * _shape_volume(s) / vol
            g.rgba = [0.8, 0.6, 0.4, 1.0] if s.role == "handle" else [0.7, 0.7, 0.75, 1.0]


def plan_obstacles(plan: Mapping[str, Any]) -> list[Any]:
    """The plan's obstacles (``obstacles``: [] for a plan without), each read as the planner
    reads an obstacle file; a malformed one is refused (SimInputError naming it): simulating
    without an obstacle the plan was checked against would judge another world."""
    entries = plan.get("obstacles") or []
    if not isinstance(entries, list):
        raise SimInputError(
            f"obstacles: expected a list of obstacles, got {type(entries).__name__}; write the"
            " plan with `irmt plan`"
        )
    out = []
    for i, entry in enumerate(entries):
        try:
            ob = Obstacle.from_json(entry, index=i)
            if ob.kind == "mesh":
                ob.geometry()  # the file is there and reads
        except ObstacleError as exc:
            raise SimInputError(f"obstacles[{i}]: {exc}") from None
        out.append(ob)
    names = [o.name for o in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SimInputError(f"obstacles: the names {dup} are used twice; give each its own")
    return out


def _add_obstacles(spec: Any, obstacles: Sequence[Any], opts: SimOptions) -> None:
    mujoco = import_mujoco()
    for ob in obstacles:
        el = spec.worldbody.add_body(name=f"{OBSTACLE_PREFIX}{ob.name}")
        pose = np.asarray(ob.pose, float)
        el.pos = pose[:3, 3]
        el.quat = _quat(pose[:3, :3])
        g = el.add_geom(name=f"{OBSTACLE_PREFIX}{ob.name}")
        if ob.kind != "mesh":
            _primitive(g, ob.kind, ob.size)
        else:
            mesh = spec.add_mesh(name=f"{OBSTACLE_PREFIX}{ob.name}_mesh")
            mesh.file = str(mujoco_mesh(Path(ob.mesh), f"obstacle {ob.name}"))
            mesh.scale = np.asarray(ob.scale, float)
            g.type = mujoco.mjtGeom.mjGEOM_MESH
            g.meshname = mesh.name
        g.friction = [0.5 * opts.friction_scale, 0.005, 0.0001]
        g.contype = _FIX_CONTYPE
        g.conaffinity = _FREE_CONAFF
        g.rgba = [0.5, 0.55, 0.6, 0.6]


# --- the whole model -----------------------------------------------------------------------


def build_model(plan: Mapping[str, Any], fixture: Any, opts: SimOptions | None = None) -> SimModel:
    """The :class:`SimModel` of ``plan`` (a plan.json dict) with ``fixture`` at its pose
    (perturbed by ``opts``). Raises :class:`MeshCompileError` for a mesh that will not compile
    (naming mesh and link), :class:`SimInputError` for a plan that lacks what is needed."""
    mujoco = import_mujoco()
    opts = opts or SimOptions()
    urdf = Path(str(plan.get("urdf") or ""))
    if not urdf.is_file():
        raise SimInputError(f"plan's urdf {str(urdf)!r}: no such file; re-plan on this machine")
    sha = plan.get("urdf_sha256")
    if sha:  # an edited URDF would be simulated as if it were the arm planned for
        got = urdf_sha256(urdf)
        if got != sha:
            raise SimInputError(
                f"plan's urdf {str(urdf)!r}: its text differs from the one planned with (sha256"
                f" {got[:12]}… here, {str(sha)[:12]}… in the plan): the arm may differ. Re-plan"
                " with this URDF"
            )
    text, effort, mesh_links = _robot_xml(urdf, [str(p) for p in plan.get("package_dirs", ())])
    try:
        spec = mujoco.MjSpec.from_string(text)
    except ValueError as exc:
        text_exc = str(exc)
        for mesh, link in mesh_links.items():
            if Path(mesh).name in text_exc:
                raise MeshCompileError(
                    f"mesh {mesh!r} of link {link!r}: MuJoCo cannot read it ({text_exc}); give"
                    " the link a closed STL or OBJ collision mesh",
                    mesh=mesh,
                    link=link,
                ) from None
        raise SimError(f"MuJoCo's URDF compiler rejects {urdf} ({text_exc})") from None
    spec.option.timestep = opts.timestep
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{opts.integrator.upper()}")
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = opts.impratio
    if opts.energy:
        spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    joint_names = tuple(plan["joint_names"])
    spec_joints = {j.name: j for j in spec.joints}
    missing = [n for n in joint_names if n not in spec_joints]
    if missing:
        raise SimInputError(
            f"plan joints {missing} are not joints MuJoCo compiled from {urdf.name} (it has "
            f"{sorted(spec_joints)}); re-plan with this URDF"
        )
    for name, j in spec_joints.items():
        if name in joint_names:
            j.armature = max(float(j.armature), opts.armature)
            j.damping = _damping(j.damping, opts.damping)
        else:
            j.armature = max(float(j.armature), 0.001)
            j.damping = _damping(j.damping, 5.0)
    for b in spec.bodies:
        if b.name != "world":
            b.gravcomp = 1.0
    robot_body_names = {b.name for b in spec.bodies if b.name != "world"}
    tool = str(plan.get("tool_frame") or "")
    if tool not in robot_body_names:
        raise SimInputError(
            f"plan's tool_frame {tool!r} is not a body MuJoCo compiled from {urdf.name}; "
            "re-plan with a tool frame that is a URDF link"
        )
    # a first compile to read the tree (which joints sit under the tool, which bodies are the arm)
    probe = _compile(spec, mesh_links)
    tool_id = probe.body(tool).id
    last_arm = max(int(probe.jnt_bodyid[probe.joint(n).id]) for n in joint_names)
    hand = _subtree(probe, last_arm) - {last_arm}
    anc = tool_id
    while anc and anc not in (last_arm,):
        anc = probe.body_parentid[anc]
    fingers = [
        probe.joint(i).name
        for i in range(probe.njnt)
        if probe.joint(i).name not in joint_names
        and probe.jnt_bodyid[i] in hand
        and int(probe.jnt_type[i])
        in (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE))
    ]
    grasp = opts.grasp
    if grasp == "auto":
        grasp = "fingers" if fingers else "attachment"
    if grasp == "fingers" and not fingers:
        raise SimInputError(
            f"SimOptions.grasp='fingers' but {urdf.name} has no finger joints under the tool; "
            "use grasp='attachment' (or 'auto')"
        )
    notes: list[str] = []
    if grasp == "attachment":
        notes.append(
            "grasp: idealised attachment (weld equality tool <-> grasped body, on at the grasp, off"
            " at the release)" + ("" if not fingers else "; the URDF's fingers are left open")
        )
    # contact filtering: arm never against arm; arm against every fixture geom
    for g in spec.geoms:
        g.contype = _ARM_CONTYPE
        g.conaffinity = _ARM_CONAFF
        g.friction = [opts.finger_friction, 0.005, 0.0001]
        g.condim = 4
    mount_pose = perturbation(np.asarray(fixture.pose), opts.object_offset, opts.object_yaw)
    _add_fixture(spec, fixture, mount_pose, opts)
    _add_obstacles(spec, plan_obstacles(plan), opts)
    for n in joint_names:
        act = spec.add_actuator(name=f"act_{n}", target=n)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        e = effort.get(n, 0.0)
        if e > 0:
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-e, e]
    finger_open, finger_closed = [], []
    if grasp == "fingers":
        for n in fingers:
            j = spec_joints[n]
            lo, hi = float(j.range[0]), float(j.range[1])
            finger_open.append(hi)
            finger_closed.append(lo)
            act = spec.add_actuator(name=f"act_{n}", target=n)
            act.trntype = mujoco.mjtTrn.mjTRN_JOINT
            act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
            act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
            kpf = opts.grip_force / 0.005
            act.gainprm[0] = kpf
            act.biasprm[:3] = [0.0, -kpf, -2.0 * math.sqrt(kpf * 0.05)]
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-opts.grip_force, opts.grip_force]
    weld_name = None
    if grasp == "attachment":
        eq = spec.add_equality(name="attach")
        eq.type = mujoco.mjtEq.mjEQ_WELD
        eq.objtype = mujoco.mjtObj.mjOBJ_BODY
        eq.name1 = tool
        eq.name2 = f"fx_{fixture.grasp.body}"
        eq.active = False
        eq.solref = [0.005, 1.0]
        weld_name = "attach"
        # the wrist's own geometry would fight the weld where it overlaps the handle
        for bname in [probe.body(b).name for b in sorted(hand | {last_arm})]:
            spec.add_exclude(bodyname1=bname, bodyname2=f"fx_{fixture.grasp.body}")
    model = _compile(spec, mesh_links)
    # gains from the joint-space inertia at the start posture
    data = mujoco.MjData(model)
    arm_qpos = np.array([model.jnt_qposadr[model.joint(n).id] for n in joint_names])
    arm_dof = np.array([model.jnt_dofadr[model.joint(n).id] for n in joint_names])
    traj = plan.get("trajectory") or {}
    if traj.get("q"):
        data.qpos[arm_qpos] = np.asarray(traj["q"][0], float)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    inertia = np.diag(full)[arm_dof]
    w = 2 * math.pi * opts.bandwidth_hz
    kp = inertia * w * w
    kv = 2.0 * inertia * w
    arm_act = np.array([model.actuator(f"act_{n}").id for n in joint_names])
    for a, p, v in zip(arm_act, kp, kv, strict=True):
        model.actuator_gainprm[a, 0] = p
        model.actuator_biasprm[a, :3] = [0.0, -p, -v]
    finger_act = (
        np.array([model.actuator(f"act_{n}").id for n in fingers], int)
        if finger_open
        else np.zeros(0, int)
    )
    finger_qpos = (
        np.array([model.jnt_qposadr[model.joint(n).id] for n in fingers], int)
        if finger_open
        else np.zeros(0, int)
    )
    robot_bodies = frozenset(model.body(n).id for n in robot_body_names)
    gripper_bodies = {model.body(probe.body(b).name).id for b in hand}
    fixture_bodies = {
        b.name: model.body(f"fx_{b.name}").id for b in (*fixture.bodies, fixture.support)
    }
    handle_geoms = set()
    gb = fixture.body(fixture.grasp.body)
    for s in gb.shapes:
        if s.role == "handle" or fixture.grasp.kind != "bar":
            handle_geoms.add(model.geom(f"fx_{gb.name}__{s.name}").id)
    geom_class = np.zeros(model.ngeom, int)
    fixture_ids = set(fixture_bodies.values())
    for gid in range(model.ngeom):
        b = int(model.geom_bodyid[gid])
        if gid in handle_geoms:
            geom_class[gid] = GEOM_HANDLE
        elif model.body(b).name.startswith(OBSTACLE_PREFIX):
            geom_class[gid] = GEOM_OBSTACLE
        elif b in fixture_ids:
            geom_class[gid] = GEOM_FIXTURE
        elif b in gripper_bodies:
            geom_class[gid] = GEOM_GRIPPER
        elif b in robot_bodies:
            geom_class[gid] = GEOM_ARM
    fixture_qpos, fixture_kind = {}, {}
    for b in fixture.bodies:
        j = b.joint
        if j.kind in ("prismatic", "revolute", "free") or b.role == "free":
            jid = model.joint(f"fx_{j.name}").id
            fixture_qpos[j.name] = int(model.jnt_qposadr[jid])
            fixture_kind[j.name] = "free" if (j.kind == "free" or b.role == "free") else j.kind
    return SimModel(
        model=model,
        grasp=grasp,
        joint_names=joint_names,
        arm_qpos=arm_qpos,
        arm_dof=arm_dof,
        arm_act=arm_act,
        finger_qpos=finger_qpos,
        finger_act=finger_act,
        finger_open=np.asarray(finger_open, float),
        finger_closed=np.asarray(finger_closed, float),
        kp=kp,
        kv=kv,
        tool_body=model.body(tool).id,
        weld=model.equality(weld_name).id if weld_name else -1,
        fixture=fixture,
        fixture_bodies=fixture_bodies,
        fixture_qpos=fixture_qpos,
        fixture_joint_kind=fixture_kind,
        geom_class=geom_class,
        robot_bodies=robot_bodies,
        mount=mount_pose,
        urdf=str(urdf),
        notes=notes,
    )
