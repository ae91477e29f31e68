"""``irmt plan`` (one interaction on one arm) and ``irmt demo`` (the built-in defaults)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from ._common import console, fail

DEMO_ROBOT = "panda"
DEMO_COMMAND = "pull open drawer"
DEMO_DISTANCE = 0.6


def _summary(plan, files: list[Path]) -> None:
    import numpy as np
    from rich.table import Table

    jp = plan.joint_path
    ok = np.asarray(jp.reached, bool)
    table = Table(title=f"{plan.robot.name}: {plan.command} ({plan.options.points} points)")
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
    table.add_row("waypoints reached", f"{int(ok.sum())}/{len(ok)} ({100 * plan.fraction:.0f} %)")
    if plan.failure:
        f = plan.failure
        table.add_row("first failure", f"waypoint {f['waypoint']}: {f['reason']} {f['detail']}")
    table.add_row("start point \\[m]", np.array2string(plan.start, precision=3))
    table.add_row("worst position error \\[mm]", worst(jp.position_error, 1e3))
    table.add_row("worst orientation error \\[deg]", worst(jp.orientation_error, 180 / math.pi))
    table.add_row("least manipulability", least(jp.manipulability))
    table.add_row("least joint-limit margin \\[rad]", least(jp.joint_margin))
    if plan.trajectory is not None:
        table.add_row("duration \\[s]", f"{plan.trajectory.t[-1]:.3f}")
    for k in ("ik", "toppra", "total"):
        table.add_row(f"time: {k} \\[ms]", f"{plan.timing_ms.get(k, float('nan')):.2f}")
    for p in files:
        table.add_row("wrote", str(p))
    console.print(table)


def _write(plan, out: Path, view: bool, plots: bool, image=None) -> list[Path]:
    from retarget.export import save_plan

    data = plan.to_json()
    files = list(save_plan(data, out))
    if view or plots:
        try:
            from retarget.viz import write_plan_outputs
        except ImportError as exc:  # the viewer is an optional part of the install
            console.print(f"[yellow]viewer unavailable ({exc}); plan files written[/yellow]")
        else:
            files += list(write_plan_outputs(data, out, html=view, plots=plots, image=image))
    return files


def register(app: typer.Typer) -> None:
    @app.command("plan")
    def plan_cmd(
        robot: Annotated[str, typer.Option(help="A built-in arm name or a URDF path.")],
        command: Annotated[str, typer.Option(help='The command, e.g. "pull open drawer".')],
        out: Annotated[Path, typer.Option(help="Folder for plan.json and trajectory.csv.")],
        prediction: Annotated[
            Path | None, typer.Option(help="A Prediction JSON (default: the motion template).")
        ] = None,
        scene: Annotated[Path | None, typer.Option(help="A scene JSON (camera, depth).")] = None,
        distance: Annotated[
            float | None, typer.Option(help="Object distance [m] along the bearing (no scene).")
        ] = None,
        height: Annotated[
            float | None, typer.Option(help="Object height [m] above the base (no scene).")
        ] = None,
        bearing: Annotated[float, typer.Option(help="Object bearing [deg] from base x.")] = 0.0,
        points: Annotated[int, typer.Option(help="Interaction points: 32, 16, 8 or 4.")] = 32,
        speed: Annotated[float, typer.Option(help="Speed scale in (0, 1].")] = 1.0,
        rate: Annotated[float, typer.Option(help="Trajectory sampling rate [Hz].")] = 100.0,
        tool_frame: Annotated[str | None, typer.Option(help="Tool frame of the URDF.")] = None,
        package_dir: Annotated[
            list[Path] | None, typer.Option(help="Folder with package:// meshes (repeat).")
        ] = None,
        grasp: Annotated[
            Path | None, typer.Option(help="A TOML of grasp-preset overrides by motion.")
        ] = None,
        approach: Annotated[bool, typer.Option(help="Add a pre-grasp waypoint.")] = True,
        view: Annotated[bool, typer.Option(help="Also write plan.html (Meshcat page).")] = False,
        plots: Annotated[bool, typer.Option(help="Also write the PNG plots.")] = False,
    ) -> None:
        """Plan one interaction on one arm; writes OUT/plan.json and OUT/trajectory.csv.

        Exit code 0 when the plan succeeded, 1 when it was written but did not succeed (its
        plan.json says where and why), 2 on bad input (nothing written).
        """
        from predictor.command import Command
        from predictor.errors import PredictionError
        from predictor.prediction import Prediction
        from predictor.templates import template_prediction
        from retarget.errors import PlanningError
        from retarget.plan import Placement, PlanOptions, plan_interaction
        from retarget.scene import STANDARD_HEIGHT, Scene
        from robots import RobotError, load_robot

        try:
            cmd = Command.parse(command)
            if prediction is not None:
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
                    bearing=math.radians(bearing),
                )
            r = load_robot(robot, tool_frame=tool_frame, package_dirs=package_dir or ())
            opts = PlanOptions(
                points=points, speed=speed, rate_hz=rate, approach=approach, grasp_overrides=grasp
            )
            plan = plan_interaction(r, pred, where, opts)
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
        the built-in camera scene. Writes plan.json, trajectory.csv, plan.html and the plots.
        """
        from predictor.templates import template_prediction
        from retarget.errors import PlanningError
        from retarget.plan import PlanOptions, plan_interaction
        from retarget.scene import Scene
        from robots import RobotError, load_robot

        try:
            r = load_robot(robot)
            pred = template_prediction(command)
            scene = Scene.standard(distance)
            plan = plan_interaction(r, pred, scene, PlanOptions())
        except (PlanningError, RobotError) as exc:
            fail(str(exc))
        files = _write(plan, out, view=True, plots=True, image=scene.image)
        _summary(plan, files)
        if not plan.success:
            raise typer.Exit(1)
