"""The bodies of ``irmt data import`` and ``irmt data synth``."""

from __future__ import annotations

import time
from pathlib import Path

import typer
from rich.table import Table

from irmt.cli._common import console, fail
from predictor.datasets import import_hotspots, load_demonstrations
from predictor.errors import PredictionError
from predictor.synthetic import generate_dataset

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


def import_layout(
    *,
    root: Path,
    out: Path,
    layout: str,
    demos: Path | None,
    annotations: Path | None,
    frames: int,
    seed: int,
    sample_rate: int,
    expand: float,
    max_clips: int,
    strict: bool,
) -> None:
    """``irmt data import``: import ROOT into OUT and print what was imported and what not."""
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


def synth(
    *,
    out: Path,
    samples: int,
    seed: int,
    image_size: str,
    frames: int,
    motion: list[str] | None,
    test_fraction: float,
    noise: float,
    name: str,
) -> None:
    """``irmt data synth``: draw the data set and say how long it took."""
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
