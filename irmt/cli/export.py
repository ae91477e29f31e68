"""``irmt export PLAN.json --format ros2|rosbag``: a plan's trajectory for ROS 2.

The options and help texts; the body is :mod:`irmt.cli.actions.export`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from irmt.cli._lazy import runs


def register(app: typer.Typer) -> None:
    app.command("export")(export_cmd)


@runs("irmt.cli.actions.export:export")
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
