"""``irmt data import`` (public layouts into ``irmt.dataset/1``) and ``irmt data synth`` (the
synthetic generator, :func:`predictor.synthetic.generate_dataset`, with the same options)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from irmt.cli._common import console, fail

__all__ = ["register"]

LAYOUTS = ("epic-hotspots",)


def _size(text: str) -> tuple[int, int]:
    try:
        parts = [int(v) for v in text.lower().replace("x", ",").split(",")]
    except ValueError:
        parts = []
    if len(parts) == 1:
        parts = parts * 2
    if len(parts) != 2 or min(parts) < 1:
        fail(f"--image-size {text!r} must be HxW (e.g. 112x112) or one side")
    return parts[0], parts[1]


def register(app: typer.Typer) -> None:
    data_app = typer.Typer(
        name="data",
        help="Build data sets: import public layouts, draw synthetic ones.",
        no_args_is_help=True,
    )
    app.add_typer(data_app, name="data")

    @data_app.command("import")
    def import_cmd(
        root: Annotated[
            Path,
            typer.Argument(metavar="ROOT", help="Folder of the layout (annotations.json ...)."),
        ],
        out: Annotated[Path, typer.Option("--out", help="New data set folder (irmt.dataset/1).")],
        layout: Annotated[
            str, typer.Option(help="Layout of ROOT: 'epic-hotspots' (interaction-hotspots EPIC).")
        ] = "epic-hotspots",
        demos: Annotated[
            Path | None,
            typer.Option(
                "--demos",
                help="Demonstrated trajectories to attach by motion: an irmt extract data set, "
                "a .json or a .csv (demo,motion,point,x,y,z).",
            ),
        ] = None,
        annotations: Annotated[
            Path | None, typer.Option(help="annotations.json if not ROOT/annotations.json.")
        ] = None,
        frames: Annotated[int, typer.Option(help="Frames T per stored clip.")] = 16,
        seed: Annotated[int, typer.Option(help="Seeds the inactive-image and demo draws.")] = 0,
        sample_rate: Annotated[int, typer.Option(help="Read every n-th clip frame.")] = 10,
        expand: Annotated[float, typer.Option(help="Box fraction added around crops.")] = 0.0,
        max_clips: Annotated[int, typer.Option(help="At most this many clips a split.")] = 0,
        strict: Annotated[
            bool, typer.Option("--strict", help="Stop at the first entry that cannot be imported.")
        ] = False,
    ) -> None:
        """Import a public data set layout; writes OUT/ and OUT/import_report.json.

        Exit 0 when samples were written (the summary counts what was not imported and why),
        1 when none could be, 2 on bad input (another layout; with --strict, the first entry
        that cannot be imported).
        """
        from rich.table import Table

        from predictor.datasets import import_hotspots, load_demonstrations
        from predictor.errors import PredictionError

        if layout not in LAYOUTS:
            fail(f"--layout {layout!r} is not known; use one of {list(LAYOUTS)}")
        if frames < 1:
            fail(f"--frames {frames} must be >= 1")
        try:
            demonstrations = load_demonstrations(demos) if demos is not None else None
            report = import_hotspots(
                root,
                out,
                demonstrations=demonstrations,
                annotations=annotations,
                frames=frames,
                seed=seed,
                sample_rate=sample_rate,
                expand=expand,
                strict=strict,
                max_clips=max_clips,
            )
        except PredictionError as exc:
            fail(str(exc))
        table = Table(title=f"import {layout}: {root} -> {out}")
        table.add_column("count")
        table.add_column("n", justify="right")
        for key, n in report.imported.items():
            table.add_row(f"imported {key}", str(n))
        for key, n in report.counts().items():
            if key != "imported":
                table.add_row(key, str(n))
        console.print(table)
        for item in report.no_motion[:10]:
            console.print(f"no motion: {item['entry']} ({item['verb']}, {item['noun']})")
        for item in report.missing_frames[:10]:
            shown = ", ".join(item["frames"][:3])
            console.print(f"missing frames: {item['entry']}: {shown}")
        if report.no_demonstration:
            listed = ", ".join(f"{m} ({n})" for m, n in report.no_demonstration.items())
            console.print(f"no demonstration for: {listed}")
        console.print(f"report: {out / 'import_report.json'}")
        if report.total == 0:
            raise typer.Exit(1)

    @data_app.command("synth")
    def synth_cmd(
        out: Annotated[Path, typer.Option("--out", help="New data set folder.")],
        samples: Annotated[int, typer.Option("--samples", "-n", help="Number of samples.")],
        seed: Annotated[int, typer.Option(help="Seed of the whole data set.")] = 0,
        image_size: Annotated[
            str, typer.Option(help="HxW [px] of images and frames (e.g. 112x112).")
        ] = "112x112",
        frames: Annotated[int, typer.Option(help="Frames T per clip.")] = 16,
        motion: Annotated[
            list[str] | None, typer.Option("--motion", help="Restrict to these motions (repeat).")
        ] = None,
        test_fraction: Annotated[float, typer.Option(help="Probability of the test split.")] = 0.2,
        noise: Annotated[float, typer.Option(help="Trajectory perturbation scale [m].")] = 0.002,
        name: Annotated[str, typer.Option(help="Recorded in dataset.json.")] = "synthetic",
    ) -> None:
        """Draw a synthetic Epic-kitchens-tra-like data set (predictor.synthetic)."""
        import time

        from predictor.errors import PredictionError
        from predictor.synthetic import generate_dataset

        size = _size(image_size)
        t0 = time.monotonic()
        try:
            n = generate_dataset(
                out,
                samples,
                seed=seed,
                image_size=size,
                frames=frames,
                motions=motion or None,
                test_fraction=test_fraction,
                noise=noise,
                name=name,
            )
        except PredictionError as exc:
            fail(str(exc))
        console.print(
            f"wrote {n} synthetic samples ({size[0]}x{size[1]} px, T = {frames}) to {out} in "
            f"{time.monotonic() - t0:.1f} s"
        )
