"""``load_robot(arm_joints=...)`` on a URDF nobody described: the tool frame defaults to the
tool-like link below the last arm joint, and joints off one chain are refused."""

from __future__ import annotations

import pytest

from robots import RobotArgumentError, UnknownFrameError, erd_share, load_robot

ARM = [f"arm_{i}_joint" for i in range(1, 8)]


@pytest.fixture(scope="module")
def tiago() -> str:
    share = erd_share()
    path = None if share is None else share / "tiago_description" / "robots" / "tiago.urdf"
    if path is None or not path.is_file():
        pytest.skip("example-robot-data without TIAGo")
    return str(path)


def test_arm_joints_without_tool_frame(tiago):
    r = load_robot(tiago, arm_joints=ARM, geometry="none")
    assert list(r.joint_names) == ARM
    assert r.tool_frame == "arm_tool_link"
    assert r.locked["torso_lift_joint"] == 0.0


def test_arm_joints_out_of_order_are_refused(tiago):
    with pytest.raises(RobotArgumentError, match="arm_2_joint") as exc:
        load_robot(tiago, arm_joints=[ARM[1], ARM[0], *ARM[2:]], geometry="none")
    assert exc.value.argument == "arm_joints"


def test_tool_frame_off_the_chain_is_refused(tiago):
    with pytest.raises(RobotArgumentError, match="head_2_link"):
        load_robot(tiago, arm_joints=ARM, tool_frame="head_2_link", geometry="none")


def test_unknown_frame_lists_close_frames(tiago):
    with pytest.raises(UnknownFrameError) as exc:
        load_robot(tiago, arm_joints=ARM, tool_frame="arm_tool", geometry="none")
    assert "arm_tool_link" in exc.value.suggestions
