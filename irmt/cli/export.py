"""``irmt export PLAN.json --format ros2|rosbag``: a plan's trajectory for ROS 2."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from irmt.cli._common import console, fail

FORMATS = ("ros2", "rosbag")


def _name(stem: str, partial: bool, suffix: str) -> str:
    return f"{stem}{'.partial' if partial else ''}{suffix}"


def register(app: typer.Typer) -> None:
    @app.command("export")
    def export_cmd(
        plan: Annotated[
            Path, typer.Argument(metavar="PLAN.json", help="The plan.json written by irmt plan.")
        ],
        format_: Annotated[
            str,
            typer.Option(
                "--format",
                help="ros2: trajectory_msgs/JointTrajectory YAML (for ros2 topic pub) and a"
                " FollowJointTrajectory goal YAML; rosbag: a rosbag2 folder (MCAP by default).",
            ),
        ] = "ros2",
        out: Annotated[
            Path | None,
            typer.Option(help="Folder for the files (default: the plan's folder)."),
        ] = None,
        partial: Annotated[
            bool,
            typer.Option(
                "--partial", help="Export a failed plan's reached prefix (files named .partial)."
            ),
        ] = False,
        topic: Annotated[
            str, typer.Option(help="Topic of the trajectory in the bag and in the printed command.")
        ] = "/joint_trajectory_controller/joint_trajectory",
        frame_id: Annotated[str, typer.Option(help="header.frame_id of the message.")] = "",
        stamp: Annotated[
            float,
            typer.Option(
                help="header.stamp [s] since the epoch (0: the controller starts on receipt);"
                " also the bag's log time."
            ),
        ] = 0.0,
        storage: Annotated[
            str, typer.Option(help="Bag storage with --format rosbag: mcap or sqlite3.")
        ] = "mcap",
    ) -> None:
        """Write a plan's trajectory for ROS 2: a JointTrajectory message as YAML (and the same
        as a FollowJointTrajectory goal), or a rosbag2 folder read by ros2 bag play and by the
        rosbags library. Names, stamps and phases are described in docs/plan-format.md."""
        from predictor.atomic import atomic_write_text as write_text_atomic
        from retarget.errors import PlanningError
        from retarget.planfile.ros2 import (
            check_stamp,
            check_topic,
            joint_trajectory_yaml,
            ros_trajectory,
            write_rosbag,
        )
        from retarget.planfile.writer import check_output_folder

        if format_ not in FORMATS:
            fail(f"--format {format_!r}: choose {' or '.join(FORMATS)}")
        try:
            check_stamp(stamp)  # before round(stamp * 1e9): NaN was an internal error
            check_topic(topic)
            tr = ros_trajectory(
                plan, partial=partial, stamp_ns=round(stamp * 1e9), frame_id=frame_id
            )
            folder = check_output_folder(out if out is not None else plan.parent)
            if format_ == "ros2":
                msg = folder / _name("joint_trajectory", tr.partial, ".yaml")
                goal = folder / _name("follow_joint_trajectory_goal", tr.partial, ".yaml")
                write_text_atomic(msg, joint_trajectory_yaml(tr))
                write_text_atomic(goal, joint_trajectory_yaml(tr, goal=True))
                console.print(f"wrote {msg}", highlight=False, markup=False)
                console.print(f"wrote {goal}", highlight=False, markup=False)
                console.print(
                    f"publish: ros2 topic pub --once {topic} trajectory_msgs/msg/JointTrajectory"
                    f' "$(cat {msg})"',
                    highlight=False,
                    markup=False,
                )
                action = topic.rsplit("/", 1)[0] + "/follow_joint_trajectory"
                console.print(
                    f"or: ros2 action send_goal {action} control_msgs/action/FollowJointTrajectory"
                    f' "$(cat {goal})"',
                    highlight=False,
                    markup=False,
                )
            else:
                bag = folder / _name("trajectory_bag", tr.partial, "")
                write_rosbag(tr, bag, topic=topic, storage=storage)
                console.print(f"wrote {bag} ({storage})", highlight=False, markup=False)
                console.print(f"play: ros2 bag play {bag}", highlight=False, markup=False)
        except PlanningError as exc:
            fail(str(exc))
        phases = ", ".join(f"{n} at {t:.2f} s" for n, t in tr.phases)
        console.print(
            f"{len(tr.t)} points over {tr.t[-1]:.3f} s, joints {', '.join(tr.joint_names)};"
            f" phases: {phases}" + (" (PARTIAL: the plan failed)" if tr.partial else ""),
            highlight=False,
            markup=False,
        )
