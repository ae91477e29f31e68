"""A URDF nobody described: the arm chain is discovered, the rest locked, guesses noted."""

from __future__ import annotations

import numpy as np
import pytest
from urdf_factory import write_urdf

from robots import load_robot

ARM = ("shoulder_yaw", "shoulder_pitch", "slide", "forearm_roll", "wrist_pitch", "wrist_roll")


@pytest.fixture()
def arm_urdf(tmp_path):
    return write_urdf(tmp_path / "arm.urdf")


def test_chain_discovered(arm_urdf):
    r = load_robot(arm_urdf)
    assert r.joint_names == ARM
    assert r.joint_types == (
        "revolute",
        "revolute",
        "prismatic",
        "continuous",
        "revolute",
        "revolute",
    )
    assert r.nv == 6 and r.nq == 7  # one continuous joint takes two coordinates
    assert r.tool_frame == "tool_tcp"
    np.testing.assert_allclose(r.approach_axis, [0, 0, 1])
    assert set(r.locked) == {"finger_left_joint", "finger_right_joint"}
    text = " ".join(r.notes)
    assert "arm chain guessed" in text and "tool frame guessed" in text and "approach" in text
    assert any("mimics" in w for w in r.warnings)


def test_tool_frame_argument_chooses_another_tip(arm_urdf):
    r = load_robot(arm_urdf, tool_frame="link5")
    assert r.joint_names == ARM[:5]
    assert r.tool_frame == "link5"


def test_zero_posture_reaches_up(arm_urdf):
    r = load_robot(arm_urdf)
    q = r.configuration(np.zeros(6))
    # 0.1 + 0.2 + 0.3 + 0.25 + 0.1 + 0.08 + 0.05 + 0.1 straight up the z axis
    np.testing.assert_allclose(r.tool_pose(q).translation, [0, 0, 1.18], atol=1e-12)
    q = r.configuration(np.array([0, 0, 0.2, 0, 0, 0]))  # the prismatic joint slides 0.2 m
    np.testing.assert_allclose(r.tool_pose(q).translation, [0, 0, 1.38], atol=1e-12)


def test_arm_joints_argument(arm_urdf):
    r = load_robot(arm_urdf, arm_joints=ARM[:4], tool_frame="link4")
    assert r.joint_names == ARM[:4]
    assert "wrist_pitch" in r.locked
