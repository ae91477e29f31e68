"""``irmt train``, ``irmt evaluate``, ``irmt predict``: IRMT-Net from the command line.

torch is imported inside the commands only, so ``irmt --help`` works without the learn extra.
``irmt train`` runs under ``torchrun`` as well (DistributedDataParallel, gloo back end)::

    torchrun --nproc_per_node 2 "$(command -v irmt)" train --data DIR --config FILE --out DIR
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Annotated

import typer

from ._common import console, fail

__all__ = ["register"]


def _need_torch() -> None:
    try:
        import torch  # noqa: F401
        import torchvision  # noqa: F401
    except ImportError as exc:
        fail(
            f"this command needs torch and torchvision ({exc}); install the learn extra: "
            "pip install 'irmt[learn]'"
        )


def _setup_logging(verbose: bool) -> None:
    logging.basicConfig(
        level=logging.INFO if verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )


def register(app: typer.Typer) -> None:
    @app.command("train")
    def train_cmd(
        data: Annotated[Path, typer.Option("--data", help="Data set folder (irmt.dataset/1).")],
        out: Annotated[Path, typer.Option("--out", help="Output folder (checkpoint, logs).")],
        config: Annotated[
            Path | None,
            typer.Option("--config", help="TOML or JSON config ([model], [loss], [train])."),
        ] = None,
        resume: Annotated[
            bool,
            typer.Option(
                "--resume/--restart", help="Continue from OUT/checkpoint.pt when it exists."
            ),
        ] = True,
        threads: Annotated[
            int | None, typer.Option(help="torch threads (overrides train.threads).")
        ] = None,
        progress: Annotated[bool, typer.Option("--progress/--no-progress")] = True,
        verbose: Annotated[bool, typer.Option("--verbose", "-v")] = False,
    ) -> None:
        """Train IRMT-Net (eq. 7, Adam); writes config.json, checkpoint.pt, loss_log.csv/png."""
        _need_torch()
        _setup_logging(verbose)
        from dataclasses import replace

        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        from predictor.errors import PredictionError
        from predictor.net.train import StepInfo, load_config, train

        try:
            cfg = load_config(config)
            if threads is not None:
                cfg = replace(cfg, train=replace(cfg.train, threads=threads))
            bar = Progress(
                TextColumn("[bold]train[/bold] epoch {task.fields[epoch]}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("loss {task.fields[loss]}"),
                TimeElapsedColumn(),
                TimeRemainingColumn(),
                console=console,
                disable=not progress or os.environ.get("RANK", "0") != "0",
                transient=False,
            )
            task = None

            def on_step(info: StepInfo) -> None:
                nonlocal task
                if task is None:
                    task = bar.add_task("train", total=info.total_steps, epoch=0, loss="-")
                bar.update(
                    task,
                    completed=info.step,
                    total=info.total_steps,
                    epoch=info.epoch,
                    loss=f"{info.losses['total']:.4f}",
                )

            with bar:
                result = train(data, out, cfg, resume=resume, on_step=on_step)
        except PredictionError as exc:
            fail(str(exc))
        if result.checkpoint is None:  # a DDP rank other than 0: rank 0 reports
            return
        last = result.history[-1] if result.history else {}
        console.print(
            f"trained {result.steps} steps in {result.elapsed_s:.0f} s (stopped by "
            f"{result.stopped_by}); last losses: "
            + ", ".join(
                f"{k} {last[k]:.4f}"
                for k in ("total", "action", "margin", "object", "trajectory")
                if k in last
            )
        )
        console.print(f"checkpoint: {result.checkpoint}")
        console.print(
            f"config: {out / 'config.json'}  log: {out / 'loss_log.csv'}, {out / 'loss_curves.png'}"
        )

    @app.command("evaluate")
    def evaluate_cmd(
        checkpoint: Annotated[Path, typer.Option("--checkpoint", help="checkpoint.pt")],
        data: Annotated[Path, typer.Option("--data", help="Data set folder.")],
        split: Annotated[str, typer.Option(help="Split to score.")] = "test",
        protocol: Annotated[
            str, typer.Option(help="'mit' (saliency benchmark) or 'hotspots' (28x28, blur).")
        ] = "mit",
        reference_split: Annotated[
            str, typer.Option(help="Split of the per-motion mean baseline ('' for none).")
        ] = "train",
        json_out: Annotated[
            Path | None, typer.Option("--json", help="Also write the figures to this file.")
        ] = None,
        threads: Annotated[int | None, typer.Option(help="torch threads.")] = None,
        verbose: Annotated[bool, typer.Option("--verbose", "-v")] = False,
    ) -> None:
        """Print Table II (KLD, SIM, AUC-J), Table III (RMS_t, RMS_p) and Table V (per motion)."""
        _need_torch()
        _setup_logging(verbose)
        import torch
        from rich.table import Table

        from predictor.errors import PredictionError
        from predictor.net.evaluate import evaluate_checkpoint

        if threads:
            torch.set_num_threads(threads)
        try:
            result = evaluate_checkpoint(
                checkpoint,
                data,
                split,
                protocol=protocol,
                reference_split=reference_split or None,
            )
        except PredictionError as exc:
            fail(str(exc))
        for title, header, rows in result.tables():
            table = Table(title=title)
            for i, col in enumerate(header):
                table.add_column(col, justify="left" if i == 0 else "right")
            for row in rows:
                table.add_row(*row)
            console.print(table)
        console.print(
            f"object accuracy {result.object_accuracy:.3f}, action accuracy (from the image) "
            f"{result.action_accuracy:.3f}"
        )
        if json_out is not None:
            from predictor.net.train import atomic_write_text

            atomic_write_text(json_out, json.dumps(result.to_json(), indent=2) + "\n")
            console.print(f"figures: {json_out}")

    @app.command("predict")
    def predict_cmd(
        image: Annotated[Path, typer.Option("--image", help="Object image (PNG/JPEG).")],
        command: Annotated[str, typer.Option("--command", help="e.g. 'pull open drawer'.")],
        checkpoint: Annotated[Path, typer.Option("--checkpoint", help="checkpoint.pt")],
        out: Annotated[Path, typer.Option("--out", help="Output folder.")],
        crop: Annotated[
            str | None,
            typer.Option(help="x1,y1,x2,y2 [px]: the object's box in IMAGE (square crop made)."),
        ] = None,
        variant: Annotated[
            str, typer.Option(help="Eq. 4 variant: 'v+c' (grad. from v and c) or 'v'.")
        ] = "v+c",
        verbose: Annotated[bool, typer.Option("--verbose", "-v")] = False,
    ) -> None:
        """Write OUT/prediction.json (for irmt plan --prediction) and OUT/heatmap.png."""
        _need_torch()
        _setup_logging(verbose)
        import numpy as np
        from PIL import Image, UnidentifiedImageError

        from predictor.command import Command
        from predictor.errors import PredictionError
        from predictor.net.infer import Predictor, save_overlay
        from predictor.region import square_crop

        if variant not in ("v", "v+c"):
            fail(f"--variant {variant!r} is not known; use 'v+c' or 'v'")
        try:
            with Image.open(image) as im:
                rgb = np.asarray(im.convert("RGB"), dtype=np.uint8).copy()
        except (OSError, UnidentifiedImageError) as exc:
            fail(f"--image {image} cannot be read as an image ({exc})")
        try:
            box = None
            if crop is not None:
                try:
                    values = [float(v) for v in crop.split(",")]
                except ValueError:
                    fail(f"--crop {crop!r} must be four numbers x1,y1,x2,y2 [px]")
                box = square_crop(values, (rgb.shape[1], rgb.shape[0]))
            cmd = Command.parse(command)
            predictor = Predictor.from_checkpoint(checkpoint)
            prediction = predictor.predict(rgb, cmd, crop=box, variant=variant)  # type: ignore[arg-type]
            out.mkdir(parents=True, exist_ok=True)
            json_path = prediction.save(out / "prediction.json")
            png_path = save_overlay(out / "heatmap.png", rgb, prediction)
        except PredictionError as exc:
            fail(str(exc))
        end = prediction.trajectory[-1]
        console.print(
            f"{cmd.action} / {cmd.object} / {cmd.motion}: trajectory end "
            f"({end[0]:+.3f}, {end[1]:+.3f}, {end[2]:+.3f}) m, heatmap "
            f"{prediction.heatmap.shape[1]}x{prediction.heatmap.shape[0]}"
        )
        console.print(f"prediction: {json_path}")
        console.print(f"heatmap: {png_path}")
