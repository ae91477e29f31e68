"""``irmt reach``: a reachability study over robots × commands × placements × point counts."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from irmt.cli._common import console, fail


def register(app: typer.Typer) -> None:
    @app.command("reach")
    def reach(
        out: Annotated[Path, typer.Option("--out", help="Output folder.")],
        robot: Annotated[
            list[str], typer.Option("--robot", help="Built-in arm or URDF path (repeat).")
        ],
        command: Annotated[
            list[str],
            typer.Option(
                "--command", help="Interaction command, e.g. 'pull open drawer' (repeat)."
            ),
        ],
        distances: Annotated[
            str, typer.Option(help="Object distances [m]: start:stop:step, a,b,c or one value.")
        ] = "0.3:1.0:0.05",
        heights: Annotated[
            str | None,
            typer.Option(
                help="Object heights above the base [m] (same forms as --distances); default:"
                " the standard scene's height, 0.1 m."
            ),
        ] = None,
        bearings: Annotated[
            str,
            typer.Option(
                help="Object bearings from the base x axis [deg] (same forms as --distances);"
                " a suffix picks the unit: -30:30:15, -30:30:15deg, 0,0.5rad."
            ),
        ] = "0",
        points: Annotated[
            str, typer.Option(help="Point counts [-] among 32,16,8,4.")
        ] = "32,16,8,4",
        prediction: Annotated[
            list[Path] | None,
            typer.Option(
                "--prediction",
                help="Prediction JSON (irmt.prediction/1) used instead of its command's "
                "template (repeat).",
            ),
        ] = None,
        backend: Annotated[str, typer.Option(help="pool (all cores), ray or serial.")] = "pool",
        address: Annotated[
            str | None, typer.Option(help="Ray cluster address (with --backend ray).")
        ] = None,
        workers: Annotated[
            int | None, typer.Option(help="Processes (pool) or CPUs of a local Ray [-].")
        ] = None,
        resume: Annotated[
            bool, typer.Option("--resume", help="Continue the study in --out.")
        ] = False,
        threshold: Annotated[
            float | None,
            typer.Option(help="Fidelity threshold for every motion [-] (default: per motion)."),
        ] = None,
        scene: Annotated[
            str,
            typer.Option(
                help="placement: the object's front at each distance (as irmt plan"
                " --distance); camera: deproject the region centre through the standard"
                " scene's camera."
            ),
        ] = "placement",
        maps: Annotated[bool, typer.Option("--maps/--no-maps", help="Write the PNG maps.")] = True,
        physics: Annotated[
            bool,
            typer.Option(
                "--physics",
                help="Also execute every plan in MuJoCo (the sim extra): sim_* columns and a"
                " Table VII in physics in summary.md.",
            ),
        ] = False,
        trials: Annotated[
            int, typer.Option(min=1, help="Physics trials per run (seeded perturbations) [-].")
        ] = 3,
        max_runs: Annotated[
            int,
            typer.Option("--max-runs", min=1, help="Refuse a study of more runs than this [-]."),
        ] = 100_000,
    ) -> None:
        """Reachability study: plan every robot × command × placement × point count.

        Appends DIR/results.csv as runs finish (--resume continues it), then writes
        DIR/summary.md (Table VII's shape per robot) and DIR/reach_<robot>_<command>.png maps.
        """
        import math

        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            ProgressColumn,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )
        from rich.text import Text

        from irmt.cli._units import parse_angles
        from irmt.reach import Runner, StudyGrid, study
        from retarget.errors import PlanningError
        from retarget.place.scene import STANDARD_HEIGHT

        if threshold is not None and not (math.isfinite(threshold) and threshold > 0):
            fail(
                f"--threshold {threshold!r}: the fidelity threshold must be a positive number"
                " (e.g. 0.05), or leave it out for each motion's own"
            )
        from irmt.reach.run import SCENE_MODES

        if scene not in SCENE_MODES:
            fail(f"--scene {scene!r}: choose one of {', '.join(SCENE_MODES)}")
        try:
            grid = StudyGrid.build(
                robot,
                command,
                _values("--distances", distances, max_runs),
                _values("--heights", heights, max_runs) if heights else (STANDARD_HEIGHT,),
                parse_angles(bearings, "--bearings"),
                points,
                prediction or [],
                max_runs=max_runs,
            )
            run_fn = Runner(threshold=threshold, scene=scene, physics=physics, trials=trials)
            _check_robots(grid.robots)
            _say_resolved(command)
        except PlanningError as exc:
            fail(str(exc))

        class RateColumn(ProgressColumn):
            def render(self, task) -> Text:  # type: ignore[no-untyped-def]
                speed = task.finished_speed or task.speed
                return Text("— runs/s" if speed is None else f"{speed:.0f} runs/s", style="cyan")

        progress = Progress(
            TextColumn("[bold]reach[/bold]"),
            BarColumn(),
            MofNCompleteColumn(),
            RateColumn(),
            TextColumn("ok {task.fields[ok]}"),
            TimeElapsedColumn(),
            TextColumn("left"),
            TimeRemainingColumn(),
            console=console,
        )
        state = {"task": None, "ok": 0}

        def on_start(todo: int, done: int) -> None:
            console.print(
                f"study: {len(grid):,} runs in the grid, {todo:,} to run", highlight=False
            )
            if done:
                console.print(f"resuming: {done} runs already in {out / 'results.csv'}")
            state["task"] = progress.add_task("reach", total=todo, ok=0)

        def on_row(row: dict) -> None:
            state["ok"] += int(bool(row["task_success"]))
            progress.update(state["task"], advance=1, ok=state["ok"])

        try:
            with progress:
                result = study(
                    grid,
                    out,
                    run_fn=run_fn,
                    backend=backend,
                    workers=workers,
                    address=address,
                    resume=resume,
                    threshold=threshold,
                    maps=maps,
                    max_runs=max_runs,
                    on_start=on_start,
                    on_row=on_row,
                )
        except KeyboardInterrupt:
            console.print(
                f"[yellow]interrupted[/yellow]: finished runs are in {out / 'results.csv'}; "
                "continue with the same command and --resume"
            )
            raise typer.Exit(130) from None
        except PlanningError as exc:
            fail(str(exc))

        rows = result.rows
        task = sum(bool(r["task_success"]) for r in rows)
        planned = sum(bool(r["success"]) for r in rows)
        errors = sum(r["status"] == "error" for r in rows)
        console.print(
            f"{len(rows)} runs ({result.ran} now, {result.runs_per_second:.1f} runs/s on "
            f"{backend}): {planned} planned, {task} task-successful, {errors} errors"
        )
        console.print(f"results: {out / 'results.csv'}")
        console.print(f"summary: {out / 'summary.md'}")
        if result.maps:
            console.print(f"maps:    {len(result.maps)} × {out}/reach_<robot>_<command>.png")


def _values(option: str, text: str, max_values: int) -> tuple[float, ...]:
    """:func:`irmt.reach.parse_range` of ``text``, its error naming ``option``."""
    from irmt.reach import ReachSpecError, parse_range

    try:
        return parse_range(text, max_values=max_values)
    except ReachSpecError as exc:
        raise ReachSpecError(f"{option}: {exc}") from None


def _say_resolved(texts: list[str]) -> None:
    """Print each command as the parser reads it, where that differs from what was typed."""
    from predictor.command import Command
    from predictor.errors import PredictionError

    for text in texts:
        try:
            resolved = str(Command.parse(text))
        except PredictionError:
            continue  # the grid reports it, naming --command
        if " ".join(text.lower().split()) != resolved:
            console.print(f"command: {text!r} read as {resolved}", highlight=False, markup=False)


def _check_robots(names: tuple[str, ...]) -> None:
    """Fail early, in the parent, on a robot that does not load (not once per run)."""
    from irmt.reach import ReachSpecError
    from robots import RobotError, load_robot

    for name in names:
        try:
            load_robot(name, geometry="none")
        except RobotError as exc:
            raise ReachSpecError(f"--robot {name!r}: {exc}") from exc
