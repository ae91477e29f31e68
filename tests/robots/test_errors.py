"""Each bad input gives its own error class and a message naming the input."""

from __future__ import annotations

import pytest
from urdf_factory import write_urdf

from robots import (
    MeshNotFoundError,
    NoMovableJointError,
    NotUrdfError,
    NotXmlError,
    RobotError,
    UnknownFrameError,
    UnknownJointError,
    UnknownRobotError,
    UrdfNotFoundError,
    load_robot,
)


def test_path_that_does_not_exist(tmp_path):
    missing = tmp_path / "nope" / "arm.urdf"
    with pytest.raises(UrdfNotFoundError, match="arm.urdf") as e:
        load_robot(missing)
    assert isinstance(e.value, RobotError)


def test_unknown_builtin_lists_close_names():
    with pytest.raises(UnknownRobotError, match="pnda") as e:
        load_robot("pnda")
    assert "panda" in e.value.suggestions


def test_not_xml_says_the_line(tmp_path):
    p = tmp_path / "broken.urdf"
    p.write_text('<?xml version="1.0"?>\n<robot name="x">\n  <link name="a">\n</robot>\n')
    with pytest.raises(NotXmlError, match="line 4") as e:
        load_robot(p)
    assert e.value.line == 4 and "broken.urdf" in str(e.value)


def test_xml_that_is_not_urdf(tmp_path):
    p = tmp_path / "scene.urdf"
    p.write_text('<?xml version="1.0"?>\n<sdf version="1.6"><model name="m"/></sdf>\n')
    with pytest.raises(NotUrdfError, match="<sdf>"):
        load_robot(p)


def test_missing_collision_mesh_names_mesh_and_folders(tmp_path):
    p = write_urdf(tmp_path / "arm.urdf")
    text = p.read_text().replace(
        '<collision><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision>',
        '<collision><geometry><mesh filename="package://ghost_pkg/meshes/link.stl"/></geometry></collision>',
        1,
    )
    p.write_text(text)
    with pytest.raises(MeshNotFoundError, match="ghost_pkg/meshes/link.stl") as e:
        load_robot(p, package_dirs=[tmp_path / "pkgs"])
    assert any(str(tmp_path / "pkgs") in s for s in e.value.searched)
    # kinematics alone still load
    assert load_robot(p, geometry="none").nv == 6


def test_missing_visual_mesh_only_warns(tmp_path):
    p = write_urdf(tmp_path / "arm.urdf")
    text = p.read_text().replace(
        '<visual><geometry><cylinder radius="0.04" length="0.1"/></geometry></visual>',
        '<visual><geometry><mesh filename="meshes/missing.dae"/></geometry></visual>',
        1,
    )
    p.write_text(text)
    r = load_robot(p)
    assert r.visual_model is None and r.collision_model is not None
    assert any("missing.dae" in w for w in r.warnings)


def test_no_movable_joint(tmp_path):
    joints = [("mount", "fixed", "base_link", "link1", "0 0 0.1", "0 0 0", "1 0 0", 0, 0)]
    p = write_urdf(tmp_path / "static.urdf", joints=joints)
    with pytest.raises(NoMovableJointError, match="static.urdf"):
        load_robot(p)


def test_unknown_tool_frame_lists_closest(tmp_path):
    p = write_urdf(tmp_path / "arm.urdf")
    with pytest.raises(UnknownFrameError, match="tool_tcpp") as e:
        load_robot(p, tool_frame="tool_tcpp")
    assert "tool_tcp" in e.value.suggestions


def test_unknown_arm_joint(tmp_path):
    p = write_urdf(tmp_path / "arm.urdf")
    with pytest.raises(UnknownJointError, match="wrist_rol") as e:
        load_robot(p, arm_joints=["shoulder_yaw", "wrist_rol"])
    assert "wrist_roll" in e.value.suggestions
