"""load_robot with wrong types or values: a RobotArgumentError (a RobotError) naming the argument,
never a foreign TypeError / ValueError / KeyError."""

from __future__ import annotations

import math

import numpy as np
import pytest
from urdf_factory import write_urdf

from robots import RobotArgumentError, RobotError, UnknownRobotError, load_robot

NAN = math.nan

# (argument, value) pairs, each wrong; the URDF is the factory's 6-DOF arm with a gripper
BAD = [
    ("name_or_path", None),
    ("name_or_path", 3),
    ("name_or_path", 2.5),
    ("name_or_path", ["panda"]),
    ("name_or_path", b"panda"),
    ("name_or_path", ""),
    ("name_or_path", "   "),
    ("name_or_path", "arm\x00.urdf"),
    ("name_or_path", "x" * 5000),
    ("name_or_path", {"robot": "panda"}),
    ("tool_frame", 3),
    ("tool_frame", ""),
    ("tool_frame", ["tool_tcp"]),
    ("package_dirs", 5),
    ("package_dirs", [None]),
    ("package_dirs", [3]),
    ("package_dirs", [""]),
    ("package_dirs", {"a": 1}),
    ("package_dirs", b"/tmp"),
    ("package_dirs", "FILE"),  # an existing file, not a folder
    ("arm_joints", "shoulder_yaw"),
    ("arm_joints", 5),
    ("arm_joints", [1, 2]),
    ("arm_joints", []),
    ("arm_joints", ["shoulder_yaw", "shoulder_yaw"]),
    ("arm_joints", ["shoulder_yaw", None]),
    ("arm_joints", ["shoulder_yaw", "hand_mount"]),  # a fixed joint
    ("locked", [1.0]),
    ("locked", "finger_left_joint"),
    ("locked", {"finger_left_joint": "open"}),
    ("locked", {"finger_left_joint": NAN}),
    ("locked", {"finger_left_joint": None}),
    ("locked", {3: 0.0}),
    ("approach_axis", "z"),
    ("approach_axis", (0, 0)),
    ("approach_axis", (0, 0, 0)),
    ("approach_axis", (NAN, 0, 1)),
    ("approach_axis", (0, 0, "1")),
    ("approach_axis", 1.0),
    ("closing_axis", (0, 1, 0, 0)),
    ("closing_axis", (True, False, False)),
    ("home", [0.0] * 3),
    ("home", "home"),
    ("home", [NAN] * 6),
    ("home", 0.0),
    ("home", [None] * 6),
    ("acceleration", -1.0),
    ("acceleration", 0),
    ("acceleration", NAN),
    ("acceleration", "fast"),
    ("acceleration", [1.0, 2.0]),
    ("acceleration", []),
    ("acceleration", [1.0] * 5 + [-1.0]),
    ("acceleration", True),
    ("geometry", None),
    ("geometry", "mesh"),
    ("geometry", ["full"]),
]


@pytest.fixture()
def arm(tmp_path):
    return write_urdf(tmp_path / "arm.urdf")


@pytest.mark.parametrize(
    ("argument", "value"), BAD, ids=[f"{a}-{i}" for i, (a, _) in enumerate(BAD)]
)
def test_wrong_argument_is_named(arm, tmp_path, argument, value):
    if value == "FILE":
        value = str(arm)
    kwargs = {argument: value}
    target = kwargs.pop("name_or_path", arm)
    with pytest.raises(RobotError) as e:
        load_robot(target, **kwargs)
    err = e.value
    plain = isinstance(value, str) and value.strip() and len(value) < 4096 and "\x00" not in value
    if argument == "name_or_path" and plain:
        assert isinstance(err, UnknownRobotError)  # a string: looked up, then refused by name
        return
    assert isinstance(err, RobotArgumentError), repr(err)
    assert err.argument == argument
    problem, _, fix = str(err).removeprefix(f"load_robot({argument}=...): ").partition(". ")
    assert str(err).startswith(f"load_robot({argument}=...): ") and problem and len(fix) > 8


def test_single_package_dir_string_is_one_folder(arm, tmp_path):
    r = load_robot(arm, package_dirs=str(tmp_path))
    assert str(tmp_path) in r.package_dirs
    assert load_robot(arm, package_dirs=None).dof == 6


def test_good_arguments_still_load(arm):
    r = load_robot(
        arm,
        tool_frame="tool_tcp",
        arm_joints=(
            "shoulder_yaw",
            "shoulder_pitch",
            "slide",
            "forearm_roll",
            "wrist_pitch",
            "wrist_roll",
        ),
        locked={"finger_left_joint": np.float64(0.02)},
        approach_axis=np.array([0, 0, 2.0]),
        closing_axis=[0, 1, 0],
        home=np.zeros(6),
        acceleration=np.float32(3.0),
        geometry="collision",
    )
    assert r.dof == 6 and r.locked["finger_left_joint"] == pytest.approx(0.02)
    np.testing.assert_allclose(r.approach_axis, [0, 0, 1])
    np.testing.assert_allclose(r.a_max, 3.0)
    assert r.visual_model is None
