"""``irmt view PLAN.json|STUDY_DIR [...]``: replay plans, or show reachability studies'
placements, in a live Meshcat viewer, or ``--html FILE`` to write one self-contained page
instead."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from irmt.cli._common import console, err_console, fail, safe


def _read_image(path: Path):
    import numpy as np

    if path.suffix.lower() == ".npy":
        try:
            img = np.load(path)
        except (OSError, ValueError) as exc:
            fail(f"--image {path}: cannot read the array ({exc})")
    else:
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as im:
                im.draft("RGB", (1024, 1024))  # a JPEG decodes at a fraction of its size
                im.thumbnail((1024, 1024))  # the viewer shows it at most 256 px wide
                img = np.asarray(im.convert("RGB"))
        except Image.DecompressionBombError as exc:
            fail(
                f"--image {path}: {str(exc).rstrip('.')}; give a smaller image (the viewer"
                " shows 256 px)"
            )
        except (OSError, UnidentifiedImageError) as exc:
            fail(f"--image {path}: not an image file ({exc}); give a PNG/JPEG or an .npy array")
    shape_ok = img.ndim == 2 or (img.ndim == 3 and img.shape[2] in (3, 4))
    if img.dtype != np.uint8 or not shape_ok or 0 in img.shape:
        fail(
            f"--image {path}: expected an (H, W), (H, W, 3) or (H, W, 4) uint8 image of at"
            f" least 1x1 pixel, got {img.dtype} {img.shape}"
        )
    return img


def register(app: typer.Typer) -> None:
    @app.command("view")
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
        host: Annotated[str, typer.Option(help="Address the live viewer listens on.")] = (
            "127.0.0.1"
        ),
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
        import math

        from irmt.viz import PlanInputError, PlanRobotError, VizError
        from irmt.viz.planio import load_plan_robot, read_plan
        from irmt.reach.view import (
            StudyInputError,
            is_study_path,
            load_study_robots,
            read_study,
        )

        if not (math.isfinite(mesh_resolution) and mesh_resolution >= 0):
            fail(
                f"--mesh-resolution {mesh_resolution}: must be a finite number >= 0 [m]"
                " (0 keeps every triangle)"
            )
        if serve_seconds is not None and not serve_seconds >= 0:  # NaN: time.sleep raised
            fail(f"--serve-seconds {serve_seconds}: must be a number of seconds >= 0")
        if html is not None:  # a device, pipe, symlink or folder there is refused, not replaced
            from retarget.planfile.writer import check_output_file

            check_output_file(html, what="--html")
        dicts, robots = [], []
        studies = False
        for path in plans:
            if is_study_path(path):
                try:
                    study = read_study(path)
                    vrs = load_study_robots(study)
                except (StudyInputError, PlanRobotError) as exc:
                    fail(str(exc))
                for vr in vrs.values():
                    for w in vr.warnings:
                        err_console.print(
                            f"[yellow]warning:[/yellow] {safe(f'{path}: {w}')}", highlight=False
                        )
                dicts.append(study)
                robots.append(vrs)
                studies = True
                continue
            try:
                plan = read_plan(path)
                vr = load_plan_robot(plan)
            except (PlanInputError, PlanRobotError) as exc:
                fail(str(exc))
            for w in vr.warnings:
                err_console.print(
                    f"[yellow]warning:[/yellow] {safe(f'{path}: {w}')}", highlight=False
                )
            dicts.append(plan)
            robots.append(vr)
        img = _read_image(image) if image is not None else None

        if html is not None and studies:
            from irmt.viz.static import write_text_atomic
            from irmt.reach.view import views_html

            page, _ = views_html(dicts, image=img, view_robots=robots, resolution=mesh_resolution)
            try:
                out = write_text_atomic(html, page)
            except OSError as exc:
                fail(f"--html {html}: cannot write the page ({exc})")
            size = out.stat().st_size
            console.print(f"wrote {out} ({size / 1e6:.2f} MB); open it in any browser")
            return

        if html is not None:
            from irmt.viz.static import plans_html, write_text_atomic

            page, _ = plans_html(dicts, image=img, view_robots=robots, resolution=mesh_resolution)
            try:
                out = write_text_atomic(html, page)
            except OSError as exc:
                fail(f"--html {html}: cannot write the page ({exc})")
            size = out.stat().st_size
            console.print(f"wrote {out} ({size / 1e6:.2f} MB); open it in any browser")
            return

        from irmt.viz.compare import add_plans
        from irmt.viz.live import start_viewer

        try:
            viewer = start_viewer(port=port, host=host)
        except VizError as exc:
            fail(str(exc))
        with viewer:
            if studies:
                from irmt.reach.view import add_views, views_caption

                lanes, _ = add_views(
                    viewer.visualizer,
                    dicts,
                    view_robots=robots,
                    image=img,
                    resolution=mesh_resolution,
                )
                console.print(views_caption(lanes), highlight=False)
            else:
                add_plans(
                    viewer.visualizer,
                    dicts,
                    view_robots=robots,
                    image=img,
                    resolution=mesh_resolution,
                )
            if port is not None and viewer.port != port:
                err_console.print(
                    f"[yellow]warning:[/yellow] port {port} is taken; using {viewer.port}",
                    highlight=False,
                )
            console.print(f"Meshcat viewer: {viewer.web_url}", highlight=False)
            console.print("open it in a browser; Ctrl-C stops the viewer", highlight=False)
            try:
                if serve_seconds is None:
                    while viewer.process.poll() is None:
                        time.sleep(0.5)
                else:
                    time.sleep(max(serve_seconds, 0.0))
            except KeyboardInterrupt:
                pass
            if viewer.process.poll() not in (None, 0) and serve_seconds is None:
                fail("the meshcat server stopped unexpectedly", code=1)
