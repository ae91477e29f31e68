"""Hostile URDFs: every bad one gets its own RobotError subclass naming the element and the fix,
through the library and the CLI (exit 2, no traceback, nothing written); the silent-wrong
classes (locked floating / planar joints, joints named like links, a 1-DOF arm) load right.

The corpus is generated here, one builder per bad input, grouped by class (see ``CORPUS``).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from typer.testing import CliRunner
from urdf_factory import SIX_DOF_GRIPPER, write_urdf

from irmt.cli import app
from retarget.errors import PlanningError
from robots import (
    BadMeshError,
    BadUrdfValueError,
    InvalidUrdfError,
    MeshOutsideError,
    NotUrdfError,
    NotXmlError,
    RobotError,
    UnsupportedJointError,
    UrdfEncodingError,
    UrdfTreeError,
    builtin_arms,
    load_robot,
)
from robots.urdf_checks import MAX_JOINTS

CYL = '<collision><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision>'


def _base(tmp: Path) -> str:
    return write_urdf(tmp / "base.urdf").read_text()


def _joint_block(text: str, name: str) -> tuple[int, int]:
    start = text.index(f'<joint name="{name}"')
    return start, text.index("</joint>", start)


def _edit_joint(text: str, joint: str, old: str, new: str) -> str:
    a, b = _joint_block(text, joint)
    block = text[a:b]
    assert old in block, (old, block)
    return text[:a] + block.replace(old, new, 1) + text[b:]


def joint_edit(joint: str, old: str, new: str):
    def build(tmp: Path) -> bytes:
        return _edit_joint(_base(tmp), joint, old, new).encode()

    return build


def text_edit(old: str, new: str, count: int = 1):
    def build(tmp: Path) -> bytes:
        text = _base(tmp)
        assert old in text, old
        return text.replace(old, new, count).encode()

    return build


def mesh(filename: str, content: bytes | None = None, name: str | None = None, scale=None):
    """The base arm with its first collision shape replaced by a mesh (written when given)."""

    def build(tmp: Path) -> bytes:
        if content is not None:
            (tmp / (name or filename)).write_bytes(content)
        s = "" if scale is None else f' scale="{scale}"'
        return (
            _base(tmp)
            .replace(
                CYL,
                f'<collision><geometry><mesh filename="{filename}"{s}/></geometry></collision>',
                1,
            )
            .encode()
        )

    return build


def encoded(encoding: str, declare: str | None = None, bom: bool = True):
    def build(tmp: Path) -> bytes:
        text = _base(tmp).replace('name="test_arm"', 'name="bras_articulé"')
        if declare is not None:
            text = text.replace(
                '<?xml version="1.0"?>', f'<?xml version="1.0" encoding="{declare}"?>'
            )
        data = text.encode(encoding)
        if not bom and data[:2] in (b"\xff\xfe", b"\xfe\xff"):
            data = data[2:]
        return data

    return build


def raw(links: list[str], joints: list[tuple[str, str, str]]):
    """A URDF from link names and (name, parent, child) revolute joints, no factory checks."""

    def build(tmp: Path) -> bytes:
        out = ['<?xml version="1.0"?>\n<robot name="r">\n']
        out += [f'  <link name="{n}"/>\n' for n in links]
        for n, p, c in joints:
            out.append(
                f'  <joint name="{n}" type="revolute"><parent link="{p}"/><child link="{c}"/>'
                '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
                "</joint>\n"
            )
        out.append("</robot>\n")
        return "".join(out).encode()

    return build


SEGMENT = ("0 0 0.01", "0 0 0", "0 0 1", -1, 1)


def chain(n: int):
    def build(tmp: Path) -> bytes:
        js = [
            (f"j{i}", "revolute", f"l{i - 1}" if i else "base_link", f"l{i}", *SEGMENT)
            for i in range(n)
        ]
        return write_urdf(tmp / "chain.urdf", joints=js).read_bytes()

    return build


def symlink_mesh(tmp: Path) -> bytes:
    (tmp / "meshes").mkdir(exist_ok=True)
    link = tmp / "meshes" / "link.stl"
    if not link.exists():
        os.symlink("/etc/passwd", link)
    return mesh("meshes/link.stl")(tmp)


def nested(depth: int):
    def build(tmp: Path) -> bytes:
        deep = "<gazebo>" + "<a>" * depth + "</a>" * depth + "</gazebo>"
        return _base(tmp).replace("</robot>", deep + "</robot>").encode()

    return build


STL_HEADER = b"\0" * 80
OBJ_OK = b"v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n"
ENTITIES = (
    '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa">'
    '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]>\n'
)

# id -> (builder, error class, words the message must hold: the element, the fix)
CORPUS = {
    # -- silent-wrong: degenerate URDFs that loaded and then misbehaved -----------------------
    "zero_axis_revolute": (
        joint_edit("shoulder_pitch", 'axis xyz="0 1 0"', 'axis xyz="0 0 0"'),
        BadUrdfValueError,
        ["shoulder_pitch", "zero vector", "unit 3-vector"],
    ),
    "zero_axis_prismatic": (
        joint_edit("slide", 'axis xyz="0 0 1"', 'axis xyz="0 0 0"'),
        BadUrdfValueError,
        ["slide", "zero vector"],
    ),
    "zero_axis_continuous": (
        joint_edit("forearm_roll", 'axis xyz="0 0 1"', 'axis xyz="0.0 -0 0e3"'),
        BadUrdfValueError,
        ["forearm_roll", "zero vector"],
    ),
    "own_parent": (
        joint_edit("shoulder_pitch", 'parent link="link1"', 'parent link="link2"'),
        UrdfTreeError,
        ["shoulder_pitch", "its own parent", "link2"],
    ),
    "mesh_scale_nan": (
        mesh("ok.obj", OBJ_OK, scale="nan nan nan"),
        BadUrdfValueError,
        ["ok.obj", "NaN"],
    ),
    "mesh_scale_huge": (
        mesh("ok.obj", OBJ_OK, scale="1e9 1e9 1e9"),
        BadUrdfValueError,
        ["ok.obj", "scale"],
    ),
    "mesh_scale_zero": (
        mesh("ok.obj", OBJ_OK, scale="0 0 0"),
        BadUrdfValueError,
        ["ok.obj", "non-zero"],
    ),
    "mesh_scale_one_zero": (
        mesh("ok.obj", OBJ_OK, scale="1 0 1"),
        BadUrdfValueError,
        ["ok.obj", "scale"],
    ),
    "mesh_scale_two_numbers": (
        mesh("ok.obj", OBJ_OK, scale="1 1"),
        BadUrdfValueError,
        ["ok.obj", "3 number"],
    ),
    "cylinder_radius_zero": (
        text_edit('cylinder radius="0.04"', 'cylinder radius="0"'),
        BadUrdfValueError,
        ["base_link", "radius", "positive"],
    ),
    "box_huge": (
        text_edit(CYL, '<collision><geometry><box size="1e9 1 1"/></geometry></collision>'),
        BadUrdfValueError,
        ["base_link", "box", "metres"],
    ),
    "sphere_nan": (
        text_edit(CYL, '<collision><geometry><sphere radius="nan"/></geometry></collision>'),
        BadUrdfValueError,
        ["base_link", "sphere", "NaN"],
    ),
    # -- numbers that Pinocchio rejected with a foreign exception ------------------------------
    "limit_lower_nan": (
        joint_edit("shoulder_pitch", 'lower="-1.8"', 'lower="nan"'),
        BadUrdfValueError,
        ["shoulder_pitch", "NaN", "finite limits"],
    ),
    "limit_upper_inf": (
        joint_edit("shoulder_pitch", 'upper="1.8"', 'upper="inf"'),
        BadUrdfValueError,
        ["shoulder_pitch", "inf"],
    ),
    "limit_velocity_nan": (
        joint_edit("wrist_roll", 'velocity="1.5"', 'velocity="NaN"'),
        BadUrdfValueError,
        ["wrist_roll", "velocity"],
    ),
    "limit_velocity_negative": (
        joint_edit("wrist_roll", 'velocity="1.5"', 'velocity="-1.5"'),
        BadUrdfValueError,
        ["wrist_roll", "negative", "positive"],
    ),
    "limit_effort_negative": (
        joint_edit("wrist_roll", 'effort="10"', 'effort="-10"'),
        BadUrdfValueError,
        ["wrist_roll", "effort", "positive"],
    ),
    "limit_lower_above_upper": (
        joint_edit("wrist_roll", 'lower="-3.0" upper="3.0"', 'lower="3.0" upper="-3.0"'),
        BadUrdfValueError,
        ["wrist_roll", "above", "swap"],
    ),
    "limit_text": (
        joint_edit("wrist_roll", 'lower="-3.0"', 'lower="three"'),
        BadUrdfValueError,
        ["wrist_roll", "not a number"],
    ),
    "origin_nan": (
        joint_edit("shoulder_pitch", 'xyz="0 0 0.2"', 'xyz="0 nan 0.2"'),
        BadUrdfValueError,
        ["shoulder_pitch", "origin", "finite metres"],
    ),
    "origin_inf_rpy": (
        joint_edit("shoulder_pitch", 'rpy="0 0 0"', 'rpy="0 -inf 0"'),
        BadUrdfValueError,
        ["shoulder_pitch", "rpy", "radians"],
    ),
    "origin_two_numbers": (
        joint_edit("shoulder_pitch", 'xyz="0 0 0.2"', 'xyz="0 0.2"'),
        BadUrdfValueError,
        ["shoulder_pitch", "3 number"],
    ),
    "origin_huge": (
        joint_edit("shoulder_pitch", 'xyz="0 0 0.2"', 'xyz="0 0 1e300"'),
        BadUrdfValueError,
        ["shoulder_pitch", "beyond"],
    ),
    "axis_nan": (
        joint_edit("shoulder_pitch", 'axis xyz="0 1 0"', 'axis xyz="0 nan 0"'),
        BadUrdfValueError,
        ["shoulder_pitch", "axis", "NaN"],
    ),
    "mass_nan": (
        text_edit('<mass value="1.0"/>', '<mass value="nan"/>'),
        BadUrdfValueError,
        ["base_link", "mass"],
    ),
    "mass_negative": (
        text_edit('<mass value="1.0"/>', '<mass value="-2"/>'),
        BadUrdfValueError,
        ["base_link", "negative"],
    ),
    "inertia_inf": (
        text_edit('ixx="0.01"', 'ixx="inf"'),
        BadUrdfValueError,
        ["base_link", "ixx", "inertias"],
    ),
    "mimic_nan": (
        text_edit(
            '<mimic joint="finger_left_joint"/>',
            '<mimic joint="finger_left_joint" multiplier="nan"/>',
        ),
        BadUrdfValueError,
        ["finger_right_joint", "multiplier"],
    ),
    "limit_missing_revolute": (
        joint_edit(
            "shoulder_pitch",
            '<limit lower="-1.8" upper="1.8" effort="10" velocity="1.5"/>',
            "",
        ),
        BadUrdfValueError,
        ["shoulder_pitch", "no <limit>", "add <limit"],
    ),
    "limit_missing_prismatic": (
        joint_edit("slide", '<limit lower="0.0" upper="0.2" effort="10" velocity="1.5"/>', ""),
        BadUrdfValueError,
        ["slide", "prismatic", "no <limit>"],
    ),
    # -- the tree -----------------------------------------------------------------------------
    "duplicate_joint": (
        joint_edit("shoulder_pitch", 'name="shoulder_pitch"', 'name="shoulder_yaw"'),
        UrdfTreeError,
        ["shoulder_yaw", "used twice", "own name"],
    ),
    "duplicate_link": (
        text_edit('<link name="link3">', '<link name="link2">'),
        UrdfTreeError,
        ["link2", "used twice", "own name"],
    ),
    "link_two_parents": (
        raw(["b", "l1", "l2"], [("j1", "b", "l1"), ("j2", "l1", "l2"), ("j3", "b", "l2")]),
        UrdfTreeError,
        ["j3", "already has parent joint", "tree"],
    ),
    "loop_detached": (
        raw(["b", "l1", "l2", "l3"], [("j1", "b", "l1"), ("j2", "l2", "l3"), ("j3", "l3", "l2")]),
        UrdfTreeError,
        ["j2", "j3", "loop", "remove one joint"],
    ),
    "loop_no_root": (
        raw(["l1", "l2"], [("j1", "l1", "l2"), ("j2", "l2", "l1")]),
        UrdfTreeError,
        ["loop"],
    ),
    "two_roots": (
        raw(["b", "l1", "stray"], [("j1", "b", "l1")]),
        UrdfTreeError,
        ["stray", "root links", "connect"],
    ),
    "child_link_missing": (
        joint_edit("wrist_roll", 'child link="link6"', 'child link="ghost"'),
        UrdfTreeError,
        ["wrist_roll", "ghost", "name one of the links"],
    ),
    "parent_element_missing": (
        joint_edit("wrist_roll", '<parent link="link5"/>', ""),
        UrdfTreeError,
        ["wrist_roll", "missing"],
    ),
    "mimic_missing_joint": (
        text_edit('<mimic joint="finger_left_joint"/>', '<mimic joint="thumb"/>'),
        UrdfTreeError,
        ["finger_right_joint", "thumb", "name the joint"],
    ),
    "joint_without_name": (
        joint_edit("wrist_roll", 'name="wrist_roll" ', ""),
        UrdfTreeError,
        ["<joint>", "no name"],
    ),
    "chain_2000": (chain(2000), UrdfTreeError, ["2000 joints", str(MAX_JOINTS)]),
    "deep_nesting": (nested(5000), UrdfTreeError, ["nest", "64"]),
    "type_spherical": (
        joint_edit("shoulder_pitch", 'type="revolute"', 'type="spherical"'),
        UnsupportedJointError,
        ["shoulder_pitch", "spherical", "revolute, continuous"],
    ),
    "type_unknown": (
        joint_edit("shoulder_pitch", 'type="revolute"', 'type="banana"'),
        UnsupportedJointError,
        ["shoulder_pitch", "banana"],
    ),
    "type_missing": (
        joint_edit("shoulder_pitch", ' type="revolute"', ""),
        UnsupportedJointError,
        ["shoulder_pitch", "None"],
    ),
    # -- the file itself ----------------------------------------------------------------------
    "utf16_bom": (encoded("utf-16", "UTF-16"), UrdfEncodingError, ["UTF-16", "UTF-8", "iconv"]),
    "utf16_no_bom": (encoded("utf-16-le", "UTF-16", bom=False), UrdfEncodingError, ["UTF-16"]),
    "utf32": (encoded("utf-32", "UTF-32"), UrdfEncodingError, ["UTF-32"]),
    "latin1": (encoded("latin-1"), UrdfEncodingError, ["0xe9", "latin-1", "UTF-8"]),
    "latin1_declared": (encoded("latin-1", "ISO-8859-1"), UrdfEncodingError, ["0xe9"]),
    "entities": (
        text_edit('<?xml version="1.0"?>\n', ENTITIES),
        InvalidUrdfError,
        ["ENTITY", "xacro"],
    ),
    "not_xml": (text_edit("</robot>", "</robo>"), NotXmlError, ["line", "mismatched tag"]),
    "empty_file": (lambda tmp: b"", NotXmlError, ["not well-formed"]),
    "root_not_robot": (text_edit("robot", "model", 2), NotUrdfError, ["<model>", "<robot>"]),
    # -- meshes outside every allowed folder --------------------------------------------------
    "mesh_dotdot_chain": (
        mesh("../../../../../../../../etc/passwd"),
        MeshOutsideError,
        ["etc/passwd", "outside", "package_dirs"],
    ),
    "mesh_absolute_system": (mesh("/etc/passwd"), MeshOutsideError, ["/etc/passwd", "outside"]),
    "mesh_absolute_dev_zero": (mesh("/dev/zero"), MeshOutsideError, ["/dev/zero", "outside"]),
    "mesh_file_uri": (mesh("file:///etc/hostname"), MeshOutsideError, ["/etc/hostname", "outside"]),
    "mesh_package_dotdot": (
        mesh("package://../../etc/passwd"),
        MeshOutsideError,
        ["package://../../etc/passwd", "not a package name"],
    ),
    "mesh_package_escapes": (
        mesh("package://pkg/../../../../etc/passwd"),
        MeshOutsideError,
        ["leaves package", "package://<package>/<path>"],
    ),
    "mesh_symlink_out": (symlink_mesh, MeshOutsideError, ["meshes/link.stl", "/etc/passwd"]),
    "mesh_no_filename": (mesh(""), BadUrdfValueError, ["base_link", "no filename"]),
    # -- lying or empty mesh files ------------------------------------------------------------
    "stl_empty": (mesh("empty.stl", b""), BadMeshError, ["empty.stl", "is empty", "re-export"]),
    "stl_lying_count": (
        mesh("lying.stl", STL_HEADER + (10**6).to_bytes(4, "little") + b"\0" * 50),
        BadMeshError,
        ["lying.stl", "1000000 triangles", "re-export"],
    ),
    "stl_no_triangle": (
        mesh("none.stl", STL_HEADER + (0).to_bytes(4, "little")),
        BadMeshError,
        ["none.stl", "no triangle"],
    ),
    "stl_truncated_header": (
        mesh("short.stl", b"\x01" * 40),
        BadMeshError,
        ["short.stl", "truncated"],
    ),
    "obj_empty": (mesh("empty.obj", b""), BadMeshError, ["empty.obj", "empty"]),
    "obj_no_face": (
        mesh("points.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"),
        BadMeshError,
        ["points.obj", "no face"],
    ),
    "obj_face_beyond_vertices": (
        mesh("bad.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
        BadMeshError,
        ["bad.obj", "vertex 9", "3 vertices"],
    ),
    "obj_garbage_face": (
        mesh("junk.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf a b c\n"),
        BadMeshError,
        ["junk.obj", "bad face"],
    ),
    "dae_garbage": (
        mesh("fake.dae", b"this is not collada\n" * 10),
        BadMeshError,
        ["fake.dae", "mesh loader"],
    ),
    "stl_text_garbage": (
        mesh("text.stl", b"hello, I am not an STL file at all" * 5),
        BadMeshError,
        ["text.stl"],
    ),
}


CORPUS_EXTRA = {
    "xacro_macro": (
        text_edit("</robot>", '<xacro:macro name="m" params="x"/></robot>'),
        InvalidUrdfError,
        ["xacro:macro", "xacro arm.urdf.xacro"],
    ),
    "xacro_property": (
        joint_edit("wrist_roll", 'xyz="0 0 0.08"', 'xyz="0 0 ${l6}"'),
        InvalidUrdfError,
        ["${", "xacro"],
    ),
}
CORPUS.update(CORPUS_EXTRA)


def _write(tmp_path: Path, case: str) -> Path:
    build = CORPUS[case][0]
    data = build(tmp_path)
    p = tmp_path / f"{case}.urdf"
    p.write_bytes(data)
    return p


def _flat(text: str) -> str:
    return " ".join(text.split())


@pytest.mark.parametrize("case", sorted(CORPUS))
def test_library_raises_the_class_naming_element_and_fix(tmp_path, case):
    _, cls, words = CORPUS[case]
    p = _write(tmp_path, case)
    with pytest.raises(cls) as e:
        load_robot(p, package_dirs=[tmp_path / "pkgs"])
    assert isinstance(e.value, RobotError)
    msg = str(e.value)
    assert p.name in msg or str(p) in msg
    for w in words:
        assert w in msg, (w, msg)
    if isinstance(e.value, InvalidUrdfError):
        assert "Fix: " in msg and e.value.fix
    if isinstance(e.value, InvalidUrdfError) and e.value.line is not None:
        assert f"line {e.value.line}" in msg and e.value.line >= 1


runner = CliRunner()


@pytest.mark.parametrize("case", sorted(CORPUS))
def test_cli_exits_2_without_traceback_and_writes_nothing(tmp_path, case):
    words = CORPUS[case][2]
    p = _write(tmp_path, case)
    res = runner.invoke(app, ["robots", "inspect", str(p)])
    assert res.exit_code == 2, res.output
    assert isinstance(res.exception, SystemExit)
    assert "Traceback" not in res.output and "error:" in res.output
    assert words[0].split("/")[-1] in _flat(res.output).replace(" ", "") or words[0] in _flat(
        res.output
    ), res.output
    out = tmp_path / "out"
    res = runner.invoke(
        app, ["plan", "--robot", str(p), "--command", "pull open drawer", "--out", str(out)]
    )
    assert res.exit_code == 2, res.output
    assert isinstance(res.exception, SystemExit) and "Traceback" not in res.output
    assert not out.exists() or not any(out.iterdir())


def test_corpus_covers_every_class():
    classes = {c for _, c, _ in CORPUS.values()}
    assert {
        BadUrdfValueError,
        UrdfTreeError,
        UnsupportedJointError,
        UrdfEncodingError,
        MeshOutsideError,
        BadMeshError,
        NotXmlError,
        NotUrdfError,
        InvalidUrdfError,
    } <= classes
    assert len(CORPUS) >= 60


# -- what must load (the controls of the corpus) --------------------------------------------


def test_allowed_mesh_paths_load(tmp_path):
    """Relative, ROS-layout ``../meshes`` and ``package://`` meshes inside the folders load."""
    pkg = tmp_path / "ws" / "my_arm"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "meshes" / "a.obj").write_bytes(OBJ_OK)
    (pkg / "urdf" / "b.obj").write_bytes(OBJ_OK)
    text = write_urdf(tmp_path / "x.urdf").read_text()
    shapes = [
        "../meshes/a.obj",
        "b.obj",
        "package://my_arm/meshes/a.obj",
        str(pkg / "urdf" / "b.obj"),
    ]
    for fn in shapes:
        text = text.replace(
            CYL, f'<collision><geometry><mesh filename="{fn}"/></geometry></collision>', 1
        )
    p = pkg / "urdf" / "arm.urdf"
    p.write_text(text)
    r = load_robot(p, package_dirs=[tmp_path / "ws"])
    assert r.collision_model.ngeoms == 11  # one shape per link
    meshes = [o.meshPath for o in r.collision_model.geometryObjects if o.meshPath.endswith(".obj")]
    assert len(meshes) == 4 and all(Path(m).is_file() for m in meshes)


def _fresh_tool_position(plan, q: np.ndarray) -> np.ndarray:
    """The tool position at arm configuration ``q`` from a fresh full model of the plan's URDF:
    every other joint at its lock value (multi-coordinate joints at their neutral)."""
    robot = plan.robot
    full = pin.buildModelFromUrdf(robot.urdf_path)
    qf = pin.neutral(full)
    for jid in range(1, full.njoints):
        name, iq, nq = full.names[jid], full.idx_qs[jid], full.nqs[jid]
        if name in robot.joint_names:
            k = robot.model.getJointId(name)
            qf[iq : iq + nq] = q[robot.model.idx_qs[k] : robot.model.idx_qs[k] + nq]
        elif nq == 1:
            qf[iq] = robot.locked[name]
        elif nq == 2 and full.nvs[jid] == 1:
            qf[iq : iq + 2] = np.cos(robot.locked[name]), np.sin(robot.locked[name])
    data = full.createData()
    pin.framesForwardKinematics(full, data, qf)
    return data.oMf[full.getFrameId(robot.tool_frame, pin.BODY)].translation.copy()


def _panda_variant(tmp_path: Path, name: str, edit) -> tuple[Path, dict]:
    """Panda's URDF, edited, written beside nothing (its meshes are package:// paths), with
    the built-in description as load_robot arguments."""
    arm = builtin_arms()["panda"]
    p = tmp_path / f"{name}.urdf"
    p.write_text(edit(arm.urdf.read_text()))
    kw = dict(
        tool_frame=arm.tool_frame,
        arm_joints=arm.arm_joints,
        locked=arm.locked,
        home=arm.home,
        acceleration=arm.acceleration,
    )
    return p, kw


def _plan(robot, distance=0.6):
    from predictor import template_prediction
    from retarget import Placement, PlanOptions, plan_interaction

    return plan_interaction(
        robot,
        template_prediction("pull open drawer"),
        Placement(distance=distance),
        PlanOptions(points=8),
    )


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_floating_and_planar_roots_lock_at_neutral_and_plan_right(tmp_path, kind):
    def add_root(text: str) -> str:
        m = re.search(r"<robot[^>]*>", text)
        root = (
            f'<link name="world"/><joint name="base_mount" type="{kind}"><parent link="world"/>'
            '<child link="panda_link0"/><axis xyz="0 0 1"/></joint>'
        )
        return text[: m.end()] + root + text[m.end() :]

    p, kw = _panda_variant(tmp_path, kind, add_root)
    r = load_robot(p, **kw)
    ref = load_robot("panda")
    assert r.joint_names == ref.joint_names and r.root_link != ref.root_link
    assert "base_mount=neutral" in " ".join(r.notes)
    q = ref.configuration(np.array([0.3, -0.4, 0.1, -1.5, 0.7, 1.2, 0.4]))
    np.testing.assert_allclose(r.tool_pose(q).homogeneous, ref.tool_pose(q).homogeneous, atol=1e-12)
    plan = _plan(r)
    assert plan.success, plan.failure
    jp = plan.joint_path
    worst = max(
        np.linalg.norm(_fresh_tool_position(plan, jp.q[i]) - plan.path.poses[i].translation)
        for i in range(len(jp.q))
    )
    assert worst < 1e-4  # the fresh model agrees: the arm is not moved 1 m by cos/sin


def test_a_value_for_a_floating_joint_is_refused(tmp_path):
    joints = [("base_mount", "floating", "world", "base_link", "0 0 0", "0 0 0", "0 0 1", 0, 0)]
    p = write_urdf(tmp_path / "f.urdf", joints=joints + list(SIX_DOF_GRIPPER))
    p.write_text(p.read_text().replace('<link name="base_link">', '<link name="world">', 1))
    with pytest.raises(RobotError, match="base_mount") as e:
        load_robot(p, locked={"base_mount": 1.0})
    assert e.value.argument == "locked" and "neutral" in str(e.value)


@pytest.mark.slow
def test_fixed_joints_named_like_their_child_links(tmp_path):
    def rename(text: str) -> str:
        blocks = re.findall(r'<joint name="[^"]+" type="fixed">.*?</joint>', text, re.S)
        for block in blocks:
            child = re.search(r'<child link="([^"]+)"', block).group(1)
            text = text.replace(block, re.sub(r'name="[^"]+"', f'name="{child}"', block, count=1))
        return text

    p, kw = _panda_variant(tmp_path, "same_names", rename)
    assert '<joint name="panda_hand_tcp" type="fixed">' in p.read_text()
    r = load_robot(p, **kw)
    ref = load_robot("panda")
    tcp = r.model.frames[r.tool_frame_id]
    assert tcp.name == "panda_hand_tcp" and tcp.type == pin.FrameType.BODY
    q = ref.configuration(np.array([0.3, -0.4, 0.1, -1.5, 0.7, 1.2, 0.4]))
    np.testing.assert_allclose(r.tool_pose(q).homogeneous, ref.tool_pose(q).homogeneous, atol=1e-12)
    np.testing.assert_allclose(
        r.frame_pose("panda_hand", q).translation,
        ref.frame_pose("panda_hand", q).translation,
        atol=1e-12,
    )
    assert len(r.collision_model.collisionPairs) == len(ref.collision_model.collisionPairs)
    plan = _plan(r)
    assert plan.success, plan.failure


def _slider(tmp_path: Path) -> Path:
    js = [
        ("slide_x", "prismatic", "base_link", "carriage", "0 0 0.5", "0 0 0", "1 0 0", 0.0, 1.0),
        ("tcp_joint", "fixed", "carriage", "tool_tcp", "0 0 0", f"0 {np.pi / 2} 0", "1 0 0", 0, 0),
    ]
    p = write_urdf(tmp_path / "slider.urdf", joints=js)
    text = p.read_text()
    first = text.index(CYL) + len(CYL)  # only the base keeps a collision shape: the bare
    p.write_text(text[:first] + text[first:].replace(CYL, ""))  # carriage would hit the handle
    return p


def test_one_dof_arm_loads_and_plans(tmp_path):
    from predictor import template_prediction
    from retarget import Placement, PlanOptions, plan_interaction

    r = load_robot(_slider(tmp_path))
    assert r.dof == 1 and r.nq == 1 and r.joint_names == ("slide_x",)
    plan = plan_interaction(
        r,
        template_prediction("pull open drawer"),
        Placement(distance=0.6, height=0.5),
        PlanOptions(points=4),
    )
    assert plan.success, plan.failure
    x = [r.tool_pose(q).translation[0] for q in plan.trajectory.q]
    assert 0.0 <= min(x) and max(x) <= 1.0 + 1e-9
    assert np.all(plan.trajectory.q[:, 0] >= 0.0) and np.all(plan.trajectory.q[:, 0] <= 1.0)
    # a revolute 1-DOF arm plans too (a result, not an exception), even if out of reach
    one = load_robot(write_urdf(tmp_path / "one.urdf", joints=[SIX_DOF_GRIPPER[0]]))
    assert one.dof == 1
    try:
        res = plan_interaction(
            one, template_prediction("pull open drawer"), Placement(distance=0.4), PlanOptions()
        )
    except PlanningError as exc:  # refused up front: the trajectory is beyond its reach
        assert "test_arm" in str(exc) and "cover" in str(exc)
    else:
        assert not res.success and res.failure["reason"] == "out_of_reach"


def test_one_dof_arm_through_the_cli(tmp_path):
    out = tmp_path / "out"
    res = runner.invoke(
        app,
        [
            *("plan", "--robot", str(_slider(tmp_path)), "--command", "pull open drawer"),
            *("--distance", "0.6", "--height", "0.5", "--points", "4", "--out", str(out)),
        ],
    )
    assert res.exit_code == 0, res.output
    assert (out / "plan.json").is_file() and (out / "trajectory.csv").is_file()


def test_huge_but_allowed_shapes_warn_that_pairs_are_unchecked(tmp_path):
    """Shapes within the size bounds but touching everything: no pair is left to check, and
    the robot says so instead of silently planning without self-collision."""
    text = write_urdf(tmp_path / "a.urdf").read_text()
    p = tmp_path / "big.urdf"
    p.write_text(
        text.replace(CYL, '<collision><geometry><box size="50 50 50"/></geometry></collision>')
    )
    r = load_robot(p)
    normal = load_robot(tmp_path / "a.urdf")
    assert len(r.collision_model.collisionPairs) == 0 < len(normal.collision_model.collisionPairs)
    assert any("touch at the home posture" in w and "(0 left)" in w for w in r.warnings)
    assert not any("touch at the home posture" in w for w in normal.warnings)


@pytest.mark.slow
def test_long_chains_do_not_recurse(tmp_path):
    """Chain discovery is iterative: a 1,500-joint tree (read by yourdfpy, no Pinocchio model)
    gives its chain without RecursionError; a 150-joint arm loads."""
    import yourdfpy

    from robots.urdf import UrdfInfo, discover_chain

    p = tmp_path / "long.urdf"
    p.write_bytes(chain(1500)(tmp_path))
    u = yourdfpy.URDF.load(
        str(p), build_scene_graph=False, load_meshes=False, load_collision_meshes=False
    )
    guess = discover_chain(UrdfInfo(str(p), u, (), (), ()))
    assert len(guess.joints) == 1500 and guess.joints[-1] == "j1499"
    p.write_bytes(chain(150)(tmp_path))
    assert load_robot(p, geometry="none").dof == 150


def test_error_line_points_at_the_element(tmp_path):
    p = _write(tmp_path, "zero_axis_revolute")
    with pytest.raises(BadUrdfValueError) as e:
        load_robot(p)
    line = p.read_text().splitlines()[e.value.line - 1]
    assert re.search(r'<axis xyz="0 0 0"', line), line


def test_movable_joints_named_like_their_child_links(tmp_path):
    """A movable joint that shares its child link's name (and a locked finger that does):
    the model reduces, the name still gives the link's pose, no collision pair is lost."""
    renamed = ("shoulder_pitch", "finger_left_joint")
    js = [(c if n in renamed else n, t, pa, c, *rest) for (n, t, pa, c, *rest) in SIX_DOF_GRIPPER]
    p = write_urdf(tmp_path / "same.urdf", joints=js)
    p.write_text(
        p.read_text().replace('<mimic joint="finger_left_joint"/>', '<mimic joint="finger_left"/>')
    )
    r = load_robot(p)
    ref = load_robot(write_urdf(tmp_path / "plain.urdf"))
    assert r.joint_names[1] == "link2" and "finger_left" in r.locked
    q = ref.configuration(np.array([0.2, 0.3, 0.05, -0.5, 0.4, 0.1]))
    np.testing.assert_allclose(r.tool_pose(q).homogeneous, ref.tool_pose(q).homogeneous, atol=1e-12)
    np.testing.assert_allclose(
        r.frame_pose("link2", q).homogeneous, ref.frame_pose("link2", q).homogeneous, atol=1e-12
    )
    assert len(r.collision_model.collisionPairs) == len(ref.collision_model.collisionPairs) > 0
    tip = load_robot(p, tool_frame="link2")
    assert tip.joint_names == ("shoulder_yaw", "link2")


def test_size_limits_refuse_before_reading(tmp_path, monkeypatch):
    import robots.urdf_checks as checks

    p = write_urdf(tmp_path / "arm.urdf")
    monkeypatch.setattr(checks, "MAX_URDF_BYTES", 1000)
    with pytest.raises(InvalidUrdfError, match="MiB limit"):
        load_robot(p)
    monkeypatch.undo()
    (tmp_path / "m.obj").write_bytes(OBJ_OK * 100)
    (tmp_path / "big.urdf").write_bytes(mesh("m.obj")(tmp_path))
    monkeypatch.setattr(checks, "MAX_MESH_BYTES", 1000)
    with pytest.raises(BadMeshError, match="m.obj") as e:
        load_robot(tmp_path / "big.urdf")
    assert "decimate" in str(e.value)
    assert load_robot(tmp_path / "big.urdf", geometry="none").dof == 6  # kinematics read no mesh


JUNK = ["", "nan", "inf", "-inf", "1e308", "0", "-0", "abc", "1 2", "1 2 3 4", "${x}", "é"]
JUNK += ["0x10", "1_0", " ", "-1", "1e-320", "package://", "..", "/", "link1", "fixed"]


@pytest.mark.slow
def test_mutated_urdfs_never_escape_the_error_tree(tmp_path):
    """300 seeded mutations of an arm with meshes (attribute values replaced by junk or
    dropped, elements dropped or doubled): each loads or raises a RobotError, never another
    exception, and whatever loads is finite."""
    import random

    (tmp_path / "ok.obj").write_bytes(OBJ_OK)
    mesh_xml = '<collision><geometry><mesh filename="ok.obj" scale="1 1 1"/></geometry></collision>'
    base = _base(tmp_path).replace(CYL, mesh_xml, 2)
    attr_re = re.compile(r'(\w+)="([^"]*)"')
    elem_re = re.compile(r"<(\w+)[^>]*/>")
    rng = random.Random(12)
    outcomes: dict[str, int] = {}
    for k in range(300):
        text = base
        for _ in range(rng.randint(1, 3)):
            op = rng.random()
            if op < 0.75:
                m = rng.choice(list(attr_re.finditer(text)))
                cut = (m.start(2), m.end(2)) if op < 0.6 else (m.start(), m.end())
                text = text[: cut[0]] + (rng.choice(JUNK) if op < 0.6 else "") + text[cut[1] :]
            else:
                m = rng.choice(list(elem_re.finditer(text)))
                doubled = m.group(0) * 2 if op > 0.9 else ""  # doubled, or dropped
                text = text[: m.start()] + doubled + text[m.end() :]
        p = tmp_path / f"m{k}.urdf"
        p.write_text(text)
        try:
            r = load_robot(p)
        except RobotError as exc:
            outcomes[type(exc).__name__] = outcomes.get(type(exc).__name__, 0) + 1
            continue
        outcomes["loaded"] = outcomes.get("loaded", 0) + 1
        assert np.all(np.isfinite(r.tool_pose(r.q_home).homogeneous))
        assert np.all(np.isfinite(r.v_max)) and np.all(r.v_max > 0)
        assert np.all(np.isfinite(r.a_max)) and r.within_limits(r.q_home, tol=1e-9)
    assert sum(outcomes.values()) == 300
    assert outcomes.get("loaded", 0) >= 10 and outcomes.get("BadUrdfValueError", 0) >= 50
