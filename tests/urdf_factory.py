"""URDFs written by the tests (not from any package)."""

from __future__ import annotations

from pathlib import Path

LINK = """  <link name="{name}">
    <inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><cylinder radius="0.04" length="{length}"/></geometry></visual>
    <collision><geometry><cylinder radius="0.04" length="{length}"/></geometry></collision>
  </link>
"""

JOINT = """  <joint name="{name}" type="{type}">
    <parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{xyz}" rpy="{rpy}"/>
    <axis xyz="{axis}"/>
{limit}  </joint>
"""


def _limit(jtype: str, lower: float, upper: float) -> str:
    if jtype == "continuous":
        return '    <limit effort="10" velocity="2.0"/>\n'
    if jtype == "fixed":
        return ""
    return f'    <limit lower="{lower}" upper="{upper}" effort="10" velocity="1.5"/>\n'


# (name, type, parent, child, xyz, rpy, axis, lower, upper)
SIX_DOF_GRIPPER = [
    ("shoulder_yaw", "revolute", "base_link", "link1", "0 0 0.1", "0 0 0", "0 0 1", -2.9, 2.9),
    ("shoulder_pitch", "revolute", "link1", "link2", "0 0 0.2", "0 0 0", "0 1 0", -1.8, 1.8),
    ("slide", "prismatic", "link2", "link3", "0 0 0.3", "0 0 0", "0 0 1", 0.0, 0.2),
    ("forearm_roll", "continuous", "link3", "link4", "0 0 0.25", "0 0 0", "0 0 1", 0, 0),
    ("wrist_pitch", "revolute", "link4", "link5", "0 0 0.1", "0 0 0", "0 1 0", -2.0, 2.0),
    ("wrist_roll", "revolute", "link5", "link6", "0 0 0.08", "0 0 0", "0 0 1", -3.0, 3.0),
    ("hand_mount", "fixed", "link6", "hand", "0 0 0.05", "0 0 0", "1 0 0", 0, 0),
    (
        "finger_left_joint",
        "prismatic",
        "hand",
        "finger_left",
        "0 0.02 0.05",
        "0 0 0",
        "0 1 0",
        0,
        0.04,
    ),
    (
        "finger_right_joint",
        "prismatic",
        "hand",
        "finger_right",
        "0 -0.02 0.05",
        "0 0 0",
        "0 -1 0",
        0,
        0.04,
    ),
    ("tcp_joint", "fixed", "hand", "tool_tcp", "0 0 0.1", "0 0 0", "1 0 0", 0, 0),
]


def write_urdf(
    path: Path, joints=SIX_DOF_GRIPPER, name: str = "test_arm", mimic: bool = True
) -> Path:
    """Write a URDF with the given joints (a 6-DOF arm with a two-finger gripper by default:
    one prismatic and one continuous arm joint, the right finger mimicking the left)."""
    links = ["base_link"] + [j[3] for j in joints]
    text = [f'<?xml version="1.0"?>\n<robot name="{name}">\n']
    text += [LINK.format(name=n, length=0.1) for n in links]
    for jn, jt, parent, child, xyz, rpy, axis, lo, hi in joints:
        block = JOINT.format(
            name=jn,
            type=jt,
            parent=parent,
            child=child,
            xyz=xyz,
            rpy=rpy,
            axis=axis,
            limit=_limit(jt, lo, hi),
        )
        if mimic and jn == "finger_right_joint":
            block = block.replace(
                "  </joint>", '    <mimic joint="finger_left_joint"/>\n  </joint>'
            )
        text.append(block)
    text.append("</robot>\n")
    path.write_text("".join(text))
    return path
