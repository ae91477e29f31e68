"""``irmt plan`` (one interaction on one arm) and ``irmt demo`` (the built-in defaults)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from irmt.cli._common import console, fail, package_dirs, safe

DEMO_ROBOT = "panda"
DEMO_COMMAND = "pull open drawer"
DEMO_DISTANCE = 0.6


def _summary(plan, files: list[Path]) -> None:
    import numpy as np
    from rich.table import Table

    jp = plan.joint_path
    ok = np.asarray(jp.reached, bool)
    table = Table(title=safe(f"{plan.robot.name}: {plan.command} ({plan.options.points} points)"))
    table.add_column("quantity")
    table.add_column("value", justify="right")

    def worst(a, scale=1.0):
        a = np.asarray(a, float)[ok]
        return f"{scale * a.max():.4g}" if a.size else "—"

    def least(a):
        a = np.asarray(a, float)[ok]
        return f"{a.min():.4g}" if a.size else "—"

    status = "[green]yes[/green]" if plan.success else "[red]no[/red]"
    table.add_row("success", status)
    prefix = round(plan.fraction * len(ok))
    table.add_row(
        "waypoints reached in a row from the start",
        f"{prefix}/{len(ok)} ({100 * plan.fraction:.0f} %: the plan's fraction)",
    )
    table.add_row("waypoints reached anywhere", f"{int(ok.sum())}/{len(ok)}")
    if plan.failure:
        f = plan.failure
        table.add_row(
            "first failure", safe(f"waypoint {f['waypoint']}: {f['reason']} {f['detail']}")
        )
    table.add_row("start point \\[m]", np.array2string(plan.start, precision=3))
    table.add_row("worst position error \\[mm]", worst(jp.position_error, 1e3))
    table.add_row("worst orientation error \\[deg]", worst(jp.orientation_error, 180 / math.pi))
    table.add_row("least manipulability", least(jp.manipulability))
    table.add_row("least joint-limit margin \\[rad]", least(jp.joint_margin))
    low = _low_margin(plan)
    if low is not None:
        name, share, default = low
        table.add_row(
            "[bold yellow]warning: joint near its limit[/bold yellow]",
            f"[bold yellow]{safe(name)} within {100 * share:.2f} % of its range"
            f" (< {100 * default:.0f} %)[/bold yellow]",
        )
    if plan.trajectory is not None:
        table.add_row("duration \\[s]", f"{plan.trajectory.t[-1]:.3f}")
    quality = getattr(plan, "quality", None)
    if quality is not None:
        d, tol = quality.deviation, quality.tolerance
        table.add_row(
            "tool off its path, worst \\[mm, deg]",
            f"{1e3 * d.position:.3g}, {math.degrees(d.angle):.3g} (tolerance"
            f" {1e3 * tol.position:.3g}, {math.degrees(tol.angle):.3g}; at 1 kHz)",
        )
        table.add_row("accelerations", quality.profile)
    if getattr(plan, "transit", None) is not None:
        tr = plan.transit
        table.add_row("transit", f"{tr.method} ({'found' if tr.success else tr.reason})")
    if getattr(plan, "phases", None):
        table.add_row(
            "phases", ", ".join(f"{p.name} {p.t_end - p.t_start:.2f} s" for p in plan.phases)
        )
    if getattr(plan, "collision", None) is not None:
        c = plan.collision
        table.add_row(
            "collision check",
            f"{c.samples} postures, ≤ {1e3 * c.max_step:.0f} mm apart:"
            f" {'clear' if c.hit is None else 'contact'}",
        )
    for note in getattr(plan, "notes", ()):
        table.add_row("note", safe(note))
    for k in ("ik", "toppra", "total"):
        table.add_row(f"time: {k} \\[ms]", f"{plan.timing_ms.get(k, float('nan')):.2f}")
    for p in files:
        table.add_row("wrote", safe(p))
    console.print(table)


def _low_margin(plan) -> tuple[str, float, float] | None:
    """The joint that comes closest to a position limit along the trajectory (or the reached
    waypoints), as (name, margin / range, default margin fraction), when that is under the
    planner's default margin (3 % of the range); else None."""
    import numpy as np

    from retarget.ik.options import IkOptions

    default = IkOptions().limit_margin_fraction
    r = plan.robot
    if plan.trajectory is not None:
        q = np.atleast_2d(plan.trajectory.positions_nv())
    else:
        jp = plan.joint_path
        q = np.array([r.angles(x) for x, ok in zip(jp.q, jp.reached, strict=True) if ok])
    if q.size == 0:
        return None
    lo, hi = r.angle_limits()  # per velocity coordinate, ±inf for continuous joints
    limited = np.isfinite(lo) & np.isfinite(hi)
    if q.shape[1] != lo.size or not limited.any():
        return None
    span = np.where(limited, hi - lo, 1.0)
    margin = np.minimum(q - lo, hi - q).min(axis=0) / span
    margin = np.where(limited, margin, np.inf)
    j = int(np.argmin(margin))
    if margin[j] >= default - 1e-3:  # at the planner's own margin (it keeps 3 %) is not under
        return None
    return r.joint_names[j], float(max(margin[j], 0.0)), default


def _say_resolved(text: str, cmd) -> None:
    """Print the command as the parser understood it when it differs from what was typed."""
    resolved = str(cmd)
    if " ".join(text.lower().split()) != resolved:
        console.print(
            f"command: {safe(repr(text))} read as [bold]{resolved}[/bold] (motion {cmd.motion!r});"
            " `irmt motions` lists the words",
            highlight=False,
        )


def _write(plan, out: Path, view: bool, plots: bool, image=None) -> list[Path]:
    from retarget.planfile.writer import write_plan_set  # one set: swapped in whole or not at all

    data = plan.to_json()

    def extras(stage: Path) -> list[Path]:
        if not (view or plots):
            return []
        try:
            from irmt.viz import write_plan_outputs
        except ImportError as exc:  # the viewer is an optional part of the install
            console.print(f"[yellow]viewer unavailable ({exc}); plan files written[/yellow]")
            return []
        return list(write_plan_outputs(data, stage, html=view, plots=plots, image=image))

    return write_plan_set(data, out, extras=extras)


def register(app: typer.Typer) -> None:
    @app.command("plan")
    def plan_cmd(
        robot: Annotated[str, typer.Option(help="A built-in arm name or a URDF path.")],
        command: Annotated[str, typer.Option(help='The command, e.g. "pull open drawer".')],
        out: Annotated[Path, typer.Option(help="Folder for plan.json and trajectory.csv.")],
        prediction: Annotated[
            Path | None,
            typer.Option(
                help="A Prediction JSON (default: the motion template), or the detections.json"
                " / folder of irmt predict --detect (pick the object with --object)."
            ),
        ] = None,
        object_index: Annotated[
            int | None,
            typer.Option(
                "--object",
                help="With a detections file: the detected object to plan (0: best score).",
            ),
        ] = None,
        scene: Annotated[Path | None, typer.Option(help="A scene JSON (camera, depth).")] = None,
        distance: Annotated[
            float | None,
            typer.Option(help="Object distance [m] along the bearing (no scene; default 0.6 m)."),
        ] = None,
        height: Annotated[
            float | None,
            typer.Option(help="Object height [m] above the base (no scene; default 0.1 m)."),
        ] = None,
        bearing: Annotated[
            str,
            typer.Option(
                help="Object bearing from the base x axis, counter-clockwise [deg]; a suffix"
                " picks the unit: 30, 30deg, 0.52rad."
            ),
        ] = "0",
        points: Annotated[int, typer.Option(help="Interaction points [-]: 32, 16, 8 or 4.")] = 32,
        speed: Annotated[float, typer.Option(help="Speed scale [-], in (0, 1].")] = 1.0,
        rate: Annotated[float, typer.Option(help="Trajectory sampling rate [Hz].")] = 100.0,
        tool_frame: Annotated[str | None, typer.Option(help="Tool frame of the URDF.")] = None,
        package_dir: Annotated[
            list[Path] | None, typer.Option(help="Folder with package:// meshes (repeat).")
        ] = None,
        grasp: Annotated[
            Path | None, typer.Option(help="A TOML of grasp-preset overrides by motion.")
        ] = None,
        approach: Annotated[bool, typer.Option(help="Add a pre-grasp waypoint.")] = True,
        geometry: Annotated[
            str,
            typer.Option(
                help="Robot geometry to load: collision (self-collision checks), full (also"
                " the visual meshes) or none (kinematics only, no collision checks)."
            ),
        ] = "collision",
        start_q: Annotated[
            str | None,
            typer.Option(
                "--start-q",
                help="The arm's current posture: 'home' or a JSON file (a list of joint values"
                " [rad|m] in joint order, or {joint: value}); plans the phased motion from it"
                " (transit, approach, grasp, interaction, release, retreat).",
            ),
        ] = None,
        obstacles: Annotated[
            Path | None,
            typer.Option(
                help="A JSON list of obstacles (boxes, cylinders, spheres, meshes with a pose"
                " in the base frame; docs/plan-format.md), added to the scene's."
            ),
        ] = None,
        transit_budget: Annotated[
            float, typer.Option(help="Time budget of the transit search [s].")
        ] = 1.0,
        jerk_limit: Annotated[
            bool,
            typer.Option(
                "--jerk-limit",
                help="A jerk-bounded trajectory (the arm's jerk limits, robots/arms.toml)"
                " instead of TOPP-RA's piecewise-constant accelerations.",
            ),
        ] = False,
        path_tolerance: Annotated[
            float,
            typer.Option(
                help="How far the tool may leave the straight segments between waypoints [mm]"
                " (at 1 kHz; the joint path is densified to keep it).",
            ),
        ] = 2.0,
        angle_tolerance: Annotated[
            float,
            typer.Option(help="The same for the tool's constrained rotation axes [deg]."),
        ] = 2.0,
        view: Annotated[bool, typer.Option(help="Also write plan.html (Meshcat page).")] = False,
        plots: Annotated[bool, typer.Option(help="Also write the PNG plots.")] = False,
    ) -> None:
        """Plan one interaction on one arm; writes OUT/plan.json and OUT/trajectory.csv.

        Exit code 0 when the plan succeeded, 1 when it was written but did not succeed (its
        plan.json says where and why; the reached prefix goes to trajectory.partial.csv, not
        trajectory.csv), 2 on bad input (nothing written).
        """
        from irmt.cli._units import parse_angle
        from predictor.command import Command
        from predictor.errors import PredictionError
        from predictor.prediction import Prediction
        from predictor.templates import template_prediction
        from retarget.errors import PlanningError
        from retarget.place.scene import STANDARD_HEIGHT, Scene
        from retarget.plan.pipeline import Placement, PlanOptions, plan_interaction
        from robots import RobotError, load_robot

        if geometry not in ("full", "collision", "none"):
            fail(f"--geometry {geometry!r}: choose full, collision or none")
        try:
            from retarget.planfile.writer import (
                PLAN_SET_FILES,
                check_output_file,
                check_output_folder,
            )

            check_output_folder(out, what="--out")  # refused before planning, nothing written
            for name in PLAN_SET_FILES:
                check_output_file(out / name)
            cmd = Command.parse(command)
            _say_resolved(command, cmd)
            if object_index is not None and prediction is None:
                fail(
                    "--object picks among detections: give --prediction with the"
                    " detections.json of irmt predict --detect"
                )
            if prediction is not None:
                from predictor.detect import is_detections_file, load_detected_prediction

                if is_detections_file(prediction):
                    pred = load_detected_prediction(prediction, object_index or 0)
                elif object_index is not None:
                    fail(f"--object: {prediction} is a single prediction, not a detections file")
                else:
                    pred = Prediction.load(prediction)
                if pred.command.motion != cmd.motion:
                    fail(
                        f"--command {command!r} means motion {cmd.motion!r} but the prediction"
                        f" file {prediction} answers {str(pred.command)!r}; make them agree"
                    )
            else:
                pred = template_prediction(cmd)
            if scene is not None:
                if distance is not None or height is not None:
                    fail("--scene places the object: drop --distance / --height")
                where = Scene.load(scene)
            else:
                where = Placement(
                    distance=0.6 if distance is None else distance,
                    height=STANDARD_HEIGHT if height is None else height,
                    bearing=parse_angle(bearing, "--bearing"),
                )
            r = load_robot(
                robot,
                tool_frame=tool_frame,
                package_dirs=package_dirs(package_dir),
                geometry=geometry,
            )
            from retarget.path.tolerance import PathTolerance
            from retarget.world import load_obstacles
            from retarget.world.transit import TransitOptions

            opts = PlanOptions(
                points=points,
                speed=speed,
                rate_hz=rate,
                approach=approach,
                grasp_overrides=grasp,
                transit=TransitOptions(budget=transit_budget),
                jerk_limit=jerk_limit,
                path_tolerance=PathTolerance(
                    position=1e-3 * path_tolerance, angle=math.radians(angle_tolerance)
                ),
            )
            obs = () if obstacles is None else load_obstacles(obstacles)
            plan = plan_interaction(r, pred, where, opts, start_q=start_q, obstacles=obs)
        except (PredictionError, PlanningError, RobotError) as exc:
            fail(str(exc))
        image = getattr(where, "image", None)
        files = _write(plan, out, view, plots, image=image)
        _summary(plan, files)
        if not plan.success:
            raise typer.Exit(1)

    @app.command("demo")
    def demo_cmd(
        out: Annotated[Path, typer.Option(help="Folder for the outputs.")] = Path("irmt-demo"),
        robot: Annotated[str, typer.Option(help="Arm.")] = DEMO_ROBOT,
        command: Annotated[str, typer.Option(help="Command.")] = DEMO_COMMAND,
        distance: Annotated[float, typer.Option(help="Object distance [m].")] = DEMO_DISTANCE,
    ) -> None:
        """The built-in default end to end: Panda, "pull open drawer", a camera scene at 60 cm.

        The motion template stands in for IRMT-Net; its region centre is deprojected through
        the built-in camera scene. The plan is phased from the home posture (transit,
        approach, grasp, interaction, release, retreat). Writes plan.json, trajectory.csv,
        plan.html and the plots.
        """
        from predictor.templates import template_prediction
        from retarget.errors import PlanningError
        from retarget.place.scene import Scene
        from retarget.plan.pipeline import PlanOptions, plan_interaction
        from robots import RobotError, load_robot

        try:
            r = load_robot(robot)
            pred = template_prediction(command)
            scene = Scene.standard(distance)
            plan = plan_interaction(r, pred, scene, PlanOptions(), start_q="home")
        except (PlanningError, RobotError) as exc:
            fail(str(exc))
        files = _write(plan, out, view=True, plots=True, image=scene.image)
        _summary(plan, files)
        if not plan.success:
            raise typer.Exit(1)
