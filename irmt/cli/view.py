"""``irmt view PLAN.json|STUDY_DIR [...]``: replay plans, or show reachability studies'
placements, in a live Meshcat viewer, or ``--html FILE`` to write one self-contained page
instead.

The options and help texts; the body is :mod:`irmt.cli.actions.view`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from irmt.cli._lazy import runs


def register(app: typer.Typer) -> None:
    app.command("view")(view)


@runs("irmt.cli.actions.view:view")
def view(
    plans: Annotated[
        list[Path],
        typer.Argument(
            metavar="PLAN.json|STUDY...",
            help="plan.json file(s) and/or study folders (irmt reach --out DIR, or their"
            " results.csv); several are shown side by side.",
        ),
    ],
    html: Annotated[
        Path | None,
        typer.Option("--html", help="Write one self-contained page to FILE, no server."),
    ] = None,
    port: Annotated[
        int | None,
        typer.Option(help="Web port of the live viewer [-] (a taken port: a free one)."),
    ] = None,
    host: Annotated[str, typer.Option(help="Address the live viewer listens on.")] = ("127.0.0.1"),
    image: Annotated[
        Path | None,
        typer.Option(help="Object image (PNG/JPEG or .npy) shown above the object."),
    ] = None,
    mesh_resolution: Annotated[
        float,
        typer.Option(help="Robot mesh simplification grid [m]; 0 keeps every triangle."),
    ] = 0.003,
    serve_seconds: Annotated[
        float | None,
        typer.Option(help="Stop the live viewer after this time [s] (default: at Ctrl-C)."),
    ] = None,
) -> None:
    """Replay plans, or show studies' placements, in Meshcat (live, or one offline page
    with --html).

    A plan: the robot, the object, the waypoints, the executed tool path, the failure, and
    the timed motion (the viewer's Animations panel plays, pauses and scrubs it). A study
    folder: each robot at home and every run as a sphere at its start point (green: task
    success, orange: planned but not faithful, red: not planned, grey: raised), one scene
    node per (command, point count) that the viewer's scene tree toggles. Several are
    shown side by side, each robot in its own lane.
    """
