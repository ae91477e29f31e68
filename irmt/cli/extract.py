"""``irmt extract`` (a demonstration → the data set) and ``irmt motions add`` (→ a template).

The options and help texts (the longest named below); the bodies are
:mod:`irmt.cli.actions.extract` and :mod:`irmt.cli.actions.motions`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from irmt.cli._lazy import runs

RecordingArgument = Annotated[
    Path,
    typer.Argument(
        metavar="RECORDING",
        help="A recording folder (depth/*.png, intrinsics.json), a .npz, or a rosbag2 "
        "bag (a folder with metadata.yaml, sqlite3 or MCAP, or one .mcap file): its "
        "sensor_msgs/Image depth topic (16UC1/mono16 mm or 32FC1 m), CameraInfo "
        "intrinsics and header stamps; frame i = the i-th depth message.",
    ),
]
DepthTopicOption = Annotated[
    str | None,
    typer.Option(
        help="rosbag2 only: the depth Image topic (default: the only one with a depth "
        "encoding, 16UC1, mono16 or 32FC1)."
    ),
]
ColorTopicOption = Annotated[
    str | None,
    typer.Option(
        help="rosbag2 only: a colour Image topic (rgb8/bgr8) registered to the depth, "
        "paired by index (default: none read)."
    ),
]
InfoTopicOption = Annotated[
    str | None,
    typer.Option(
        help="rosbag2 only: the CameraInfo topic of the depth stream (default: the only "
        "one, or the camera_info beside the depth topic); not with --intrinsics."
    ),
]


def register(app: typer.Typer) -> None:
    app.command("extract")(extract_cmd)
    motions = typer.Typer(
        help="The command vocabulary (actions, objects, motions); user motions from"
        " demonstrations.",
        invoke_without_command=True,
        no_args_is_help=False,
    )
    motions.callback()(motions_list)
    motions.command("add")(motions_add)
    app.add_typer(motions, name="motions")


@runs("irmt.cli.actions.extract:extract")
def extract_cmd(
    recording: RecordingArgument,
    boxes: Annotated[
        Path, typer.Option(help="Hand boxes: CSV or JSON rows frame,x1,y1,x2,y2,score.")
    ],
    motion: Annotated[str, typer.Option(help='The motion shown, e.g. "pull open".')],
    out: Annotated[Path, typer.Option(help="The data set folder (created if absent).")],
    object_: Annotated[
        str | None,
        typer.Option("--object", help="The object (default: the motion's first)."),
    ] = None,
    action: Annotated[
        str | None, typer.Option(help="The action (needed for a new motion).")
    ] = None,
    intrinsics: Annotated[
        Path | None, typer.Option(help="Intrinsics JSON (default: the recording's).")
    ] = None,
    camera_pose: Annotated[
        Path | None,
        typer.Option(help="Camera pose in the base frame, JSON (default: the recording's)."),
    ] = None,
    depth_scale: Annotated[
        float | None, typer.Option(help="Depth scale [m/unit] (default: the recording's).")
    ] = None,
    depth_topic: DepthTopicOption = None,
    color_topic: ColorTopicOption = None,
    info_topic: InfoTopicOption = None,
    depth_window: Annotated[int, typer.Option(help="Depth median window [px].")] = 5,
    min_depth: Annotated[float, typer.Option(help="Nearest valid depth [m].")] = 0.1,
    max_depth: Annotated[float, typer.Option(help="Farthest valid depth [m].")] = 10.0,
    max_depth_change: Annotated[
        float,
        typer.Option(
            help="Largest relative depth change from the previous kept centre [-] (0: off)."
        ),
    ] = 0.10,
    filter_width: Annotated[int, typer.Option(help="Moving-average width [frames] (1: off).")] = 5,
    min_score: Annotated[float, typer.Option(help="Ignore boxes scoring below this [-].")] = 0.0,
    sample_id: Annotated[
        str | None, typer.Option("--id", help="Sample id (default from motion+recording).")
    ] = None,
    split: Annotated[str, typer.Option(help="train, val or test.")] = "train",
    plot: Annotated[
        Path | None, typer.Option(help="PNG path (default OUT/plots/<id>.png).")
    ] = None,
    prediction: Annotated[
        Path | None,
        typer.Option(help="Also write the trajectory as a Prediction JSON (irmt plan)."),
    ] = None,
) -> None:
    """Extract the hand trajectory of a demonstration (Section IV.B) and append it, with its
    motion label, to a data set; writes a PNG of the raw centres, the kept ones and the
    final trajectory. Nothing is appended when anything fails (exit code 2).

    RECORDING may be a rosbag2 bag (e.g. from realsense-ros): the depth topic is found by
    its encoding (or --depth-topic), the intrinsics come from its CameraInfo topic (or
    --intrinsics), the times from the header stamps; the camera pose from camera_pose.json
    in the bag folder or --camera-pose."""


@runs("irmt.cli.actions.motions:list_motions")
def motions_list(
    ctx: typer.Context,
    folder: Annotated[
        Path | None, typer.Option(help="User motion folder (default $IRMT_HOME/motions).")
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print JSON instead of tables.")] = False,
) -> None:
    """List the words a command may use: every motion (its action, objects and what it
    does, built-in or user), then every action and every object. A command is a motion
    and an object, e.g. "pull open drawer"."""


@runs("irmt.cli.actions.motions:add")
def motions_add(
    name: Annotated[
        str, typer.Argument(metavar="NAME", help='The new motion\'s name, e.g. "wipe".')
    ],
    from_: Annotated[Path, typer.Option("--from", help="The data set to read.")],
    motion: Annotated[
        str | None, typer.Option(help="The data set's motion label (default: NAME).")
    ] = None,
    action: Annotated[str | None, typer.Option(help="Its action (default: the samples').")] = None,
    object_: Annotated[
        list[str] | None,
        typer.Option("--object", help="Objects it applies to (repeat; default: samples')."),
    ] = None,
    description: Annotated[str, typer.Option(help="Free text.")] = "",
    align: Annotated[bool, typer.Option(help="Align headings before averaging.")] = True,
    folder: Annotated[
        Path | None, typer.Option(help="User motion folder (default $IRMT_HOME/motions).")
    ] = None,
    force: Annotated[bool, typer.Option(help="Replace an existing user motion.")] = False,
) -> None:
    """Make a template from the recorded trajectories of a motion (their mean after
    aligning their headings) and save it as a user motion that irmt plan --command uses
    like a built-in one."""
