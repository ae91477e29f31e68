"""``irmt extract`` (a demonstration → the data set) and ``irmt motions add`` (→ a template)."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Annotated, Any

import typer

from irmt.cli._common import console, fail


def _slug(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9]+", "-", text).strip("-")
    return s or "x"


def _labels(motion: str, action: str | None, obj: str | None) -> tuple[str, str, str, bool]:
    """(motion, action, object, known) for a motion name, from the vocabulary or the options."""
    from predictor.vocabulary import closest, default_vocabulary

    vocab = default_vocabulary()
    name = " ".join(motion.lower().split())
    if name in vocab:
        spec = vocab.motion(name)
        if action is not None and action != spec.action:
            fail(
                f"--action {action!r} contradicts motion {spec.name!r}, whose action is "
                f"{spec.action!r}; drop --action"
            )
        return spec.name, spec.action, obj or spec.objects[0], True
    if action is None or obj is None:
        near = closest(name, vocab.motion_names)
        fail(
            f"motion {motion!r} is not in the vocabulary"
            + (f" (closest: {', '.join(near)})" if near else "")
            + "; to record a new motion give its --action and --object too"
        )
    return name, " ".join(action.lower().split()), " ".join(obj.lower().split()), False


def _unique_id(existing: set[str], base: str) -> str:
    base = base[:120]
    if base not in existing:
        return base
    k = 2
    while f"{base}-{k}" in existing:
        k += 1
    return f"{base}-{k}"


def _read_text(flag: str, path: Path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        fail(f"{flag} {str(path)!r}: cannot read it ({reason}); give a UTF-8 JSON file")


def _jsonable(value: Any) -> Any:
    import numpy as np

    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def register(app: typer.Typer) -> None:
    @app.command("extract")
    def extract_cmd(
        recording: Annotated[
            Path,
            typer.Argument(
                metavar="RECORDING",
                help="A recording folder (depth/*.png, intrinsics.json), a .npz, or a rosbag2 "
                "bag (a folder with metadata.yaml, sqlite3 or MCAP, or one .mcap file): its "
                "sensor_msgs/Image depth topic (16UC1/mono16 mm or 32FC1 m), CameraInfo "
                "intrinsics and header stamps; frame i = the i-th depth message.",
            ),
        ],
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
        depth_topic: Annotated[
            str | None,
            typer.Option(
                help="rosbag2 only: the depth Image topic (default: the only one with a depth "
                "encoding, 16UC1, mono16 or 32FC1)."
            ),
        ] = None,
        color_topic: Annotated[
            str | None,
            typer.Option(
                help="rosbag2 only: a colour Image topic (rgb8/bgr8) registered to the depth, "
                "paired by index (default: none read)."
            ),
        ] = None,
        info_topic: Annotated[
            str | None,
            typer.Option(
                help="rosbag2 only: the CameraInfo topic of the depth stream (default: the only "
                "one, or the camera_info beside the depth topic); ignored with --intrinsics."
            ),
        ] = None,
        depth_window: Annotated[int, typer.Option(help="Depth median window [px].")] = 5,
        min_depth: Annotated[float, typer.Option(help="Nearest valid depth [m].")] = 0.1,
        max_depth: Annotated[float, typer.Option(help="Farthest valid depth [m].")] = 10.0,
        max_depth_change: Annotated[
            float,
            typer.Option(
                help="Largest relative depth change from the previous kept centre [-] (0: off)."
            ),
        ] = 0.10,
        filter_width: Annotated[
            int, typer.Option(help="Moving-average width [frames] (1: off).")
        ] = 5,
        min_score: Annotated[
            float, typer.Option(help="Ignore boxes scoring below this [-].")
        ] = 0.0,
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
        from predictor.camera import Intrinsics
        from predictor.command import Command
        from predictor.dataset import (
            DATASET_FILE,
            Sample,
            append_sample,
            create_dataset,
            load_info,
            load_samples,
        )
        from predictor.errors import PredictionError
        from predictor.extraction import ExtractionOptions, extract_trajectory, plot_extraction
        from predictor.extraction.plot import write_bytes_atomic
        from predictor.prediction import Prediction
        from predictor.recording import as_pose_matrix, load_hand_boxes, load_recording
        from predictor.vocabulary import default_vocabulary

        name, act, obj, _known = _labels(motion, action, object_)
        if not max_depth_change >= 0:  # NaN too
            fail(
                f"--max-depth-change {max_depth_change} must be a relative change >= 0 (the "
                "paper: 0.1; 0 turns the step off)"
            )
        for flag, target in (("--plot", plot), ("--prediction", prediction)):
            if target is not None and target.is_dir():
                fail(f"{flag} {str(target)!r} is a folder; give a file path")
            if target is not None and any(p.exists() and not p.is_dir() for p in target.parents):
                fail(f"{flag} {str(target)!r}: a parent of it is a file, not a folder")
        try:
            cam = None
            if intrinsics is not None:
                cam = Intrinsics.from_json(_read_text("--intrinsics", intrinsics))
            rec = load_recording(
                recording,
                cam,
                depth_topic=depth_topic,
                color_topic=color_topic,
                info_topic=info_topic,
            )
            pose = None
            if camera_pose is not None:
                text = _read_text("--camera-pose", camera_pose)
                try:
                    data = json.loads(text)
                except json.JSONDecodeError as exc:
                    fail(f"--camera-pose {str(camera_pose)!r}: not valid JSON ({exc})")
                pose = as_pose_matrix(data, f"--camera-pose {camera_pose}")
            hand = load_hand_boxes(boxes)
            opts = ExtractionOptions(
                depth_window=depth_window,
                depth_scale=depth_scale,
                depth_range=(min_depth, max_depth),
                max_depth_change=max_depth_change if max_depth_change > 0 else None,
                filter_width=filter_width,
                min_score=min_score,
            )
            ex = extract_trajectory(rec, hand, None, pose, opts)
            used_pose = pose if pose is not None else rec.camera_pose
            # Check the labels against the data set before anything is written.
            ds_exists = (out / DATASET_FILE).is_file()
            if ds_exists:
                info = load_info(out)
                for kind, value, allowed in (
                    ("motion", name, info.motions),
                    ("action", act, info.actions),
                    ("object", obj, info.objects),
                ):
                    if value not in allowed:
                        fail(
                            f"the data set {out} has no {kind} {value!r} in its vocabulary "
                            f"(dataset.json); append to a new data set folder, which irmt "
                            "extract creates with the motion's labels"
                        )
                existing = {s.id for s in load_samples(out, check_labels=False)}
            else:
                existing = set()
            sid = sample_id or _unique_id(
                existing, f"extract-{_slug(name)}-{_slug(Path(recording).stem)}"
            )
            if sid in existing:
                fail(f"sample id {sid!r} is already in {out}; choose another --id")
            sample = Sample(
                id=sid,
                split=split,
                action=act,
                object=obj,
                motion=name,
                source="extraction",
                meta=_jsonable(
                    {
                        "recording": str(recording),
                        "boxes": str(boxes),
                        "counts": ex.diagnostics.counts(),
                        "removed": ex.diagnostics.to_json()["removed"],
                        "start_base": ex.start,
                        "bearing": ex.bearing,
                        "options": {
                            "depth_window": opts.depth_window,
                            "depth_scale": opts.depth_scale or rec.depth_scale,
                            "depth_range": list(opts.depth_range),
                            "max_depth_change": opts.max_depth_change,
                            "filter_width": opts.filter_width,
                            "points": opts.points,
                        },
                    }
                ),
            )
            png = plot_extraction(
                ex, cam or rec.intrinsics, used_pose, title=f"{name} {obj}: {sid}"
            )
            pred = None
            if prediction is not None:
                command = Command(action=act, object=obj, motion=name)
                pred = Prediction(
                    trajectory=ex.trajectory, command=command, source=f"extraction:{recording}"
                )
            # The plot and the prediction first, then the sample: if anything fails, the
            # files written are put back as they were and nothing is appended.
            plot_path = plot if plot is not None else out / "plots" / f"{sid}.png"
            outputs: list[tuple[Path, Any]] = [
                (plot_path, lambda: write_bytes_atomic(plot_path, png))
            ]
            if pred is not None:
                outputs.append((Path(prediction), lambda: pred.save(prediction)))
            previous: list[tuple[Path, bytes | None]] = []
            try:
                for path, write in outputs:
                    old = path.read_bytes() if path.is_file() else None
                    write()
                    previous.append((path, old))
                if not ds_exists:
                    vocab = default_vocabulary()
                    create_dataset(
                        out,
                        image_size=rec.depth.shape[1:],
                        actions=tuple(dict.fromkeys((*vocab.actions, act))),
                        objects=tuple(dict.fromkeys((*vocab.objects, obj))),
                        motions=tuple(dict.fromkeys((*vocab.motion_names, name))),
                        name=out.name,
                        description="demonstrations extracted by irmt extract (Section IV.B)",
                        exist_ok=True,
                    )
                stored = append_sample(out, sample, trajectory=ex.trajectory)
            except BaseException:
                for path, old in reversed(previous):
                    if old is None:
                        path.unlink(missing_ok=True)
                    else:
                        write_bytes_atomic(path, old)
                raise
        except (PredictionError, OSError, json.JSONDecodeError) as exc:
            fail(str(exc))
        files = [out / stored.trajectory, plot_path]
        if pred is not None:
            files.append(Path(prediction))
        _summary_extract(ex, stored, files)

    motions = typer.Typer(
        help="The command vocabulary (actions, objects, motions); user motions from"
        " demonstrations.",
        invoke_without_command=True,
        no_args_is_help=False,
    )

    @motions.callback()
    def motions_list(
        ctx: typer.Context,
        folder: Annotated[
            Path | None, typer.Option(help="User motion folder (default $IRMT_HOME/motions).")
        ] = None,
        json_out: Annotated[
            bool, typer.Option("--json", help="Print JSON instead of tables.")
        ] = False,
    ) -> None:
        """List the words a command may use: every motion (its action, objects and what it
        does, built-in or user), then every action and every object. A command is a motion
        and an object, e.g. "pull open drawer"."""
        if ctx.invoked_subcommand is not None:
            return
        import json

        from rich.table import Table

        from predictor.errors import PredictionError
        from predictor.vocabulary import default_vocabulary, load_user_motions

        if folder is not None and folder.exists() and not folder.is_dir():
            fail(f"--folder {str(folder)!r} is a file; give the folder of user motions")
        try:
            vocab = default_vocabulary(user_motions=False)
            user = load_user_motions(folder, strict=False)
            vocab = vocab.extend(user) if user else vocab
        except (PredictionError, OSError) as exc:
            fail(str(exc))
        rows = [
            {
                "motion": s.name,
                "action": s.action,
                "objects": list(s.objects),
                "description": s.description,
                "source": "built-in" if s.source == "table-i" else "user",
                "file": None if s.source == "table-i" else s.source,
            }
            for s in vocab.motions
        ]
        if json_out:
            data = {"motions": rows, "actions": list(vocab.actions), "objects": list(vocab.objects)}
            print(json.dumps(data, indent=2))
            return
        table = Table(title=f"Motions ({len(rows)}; user motions: {len(user)})")
        for col in ("motion", "action", "objects", "what it does", "source"):
            table.add_column(col)
        for r in rows:
            table.add_row(
                r["motion"], r["action"], ", ".join(r["objects"]), r["description"], r["source"]
            )
        console.print(table, markup=False)
        console.print(f"actions: {', '.join(vocab.actions)}", highlight=False, markup=False)
        console.print(f"objects: {', '.join(vocab.objects)}", highlight=False, markup=False)
        console.print(
            'a command is a motion and an object, e.g. "pull open drawer"; '
            "irmt motions add NAME --from DATASET makes a new motion",
            highlight=False,
            markup=False,
        )

    @motions.command("add")
    def motions_add(
        name: Annotated[
            str, typer.Argument(metavar="NAME", help='The new motion\'s name, e.g. "wipe".')
        ],
        from_: Annotated[Path, typer.Option("--from", help="The data set to read.")],
        motion: Annotated[
            str | None, typer.Option(help="The data set's motion label (default: NAME).")
        ] = None,
        action: Annotated[
            str | None, typer.Option(help="Its action (default: the samples').")
        ] = None,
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
        import numpy as np
        from rich.table import Table

        from predictor.command import Command
        from predictor.errors import PredictionError
        from predictor.extraction.library import mean_trajectory, trajectories_of_motion
        from predictor.vocabulary import (
            MotionSpec,
            load_user_motions,
            save_user_motion,
            table_i_vocabulary,
            user_motion_folder,
        )

        new = " ".join(name.lower().split())
        label = " ".join((motion or name).lower().split())
        try:
            trajs, act, obj, ids = trajectories_of_motion(from_, label)
            result = mean_trajectory(trajs, align="yaw" if align else "none")
            target = Path(folder) if folder is not None else user_motion_folder()
            if not force and any(s.name == new for s in load_user_motions(target, strict=False)):
                fail(
                    f"a user motion {new!r} already exists in {target}; pass --force to replace it"
                )
            spec = MotionSpec(
                name=new,
                action=" ".join((action or act).lower().split()),
                objects=tuple(object_ or (obj,)),
                description=description
                or f"mean of {len(ids)} demonstrations of {label!r} from {from_}",
                trajectory=result.mean,
                source="user",
            )
            others = [s for s in load_user_motions(target, strict=False) if s.name != new]
            vocab = table_i_vocabulary().extend([*others, spec])
            try:
                Command.parse(f"{new} {spec.objects[0]}", vocab)
            except PredictionError as exc:
                fail(
                    f"the command {new + ' ' + spec.objects[0]!r} would not parse with this "
                    f"motion ({exc}); choose a name without stop words or object names"
                )
            path = save_user_motion(spec, target)
        except (PredictionError, OSError) as exc:
            fail(str(exc))
        table = Table(title=f"user motion {new!r} ({spec.action} {', '.join(spec.objects)})")
        table.add_column("quantity")
        table.add_column("value", justify="right")
        table.add_row("demonstrations", str(len(ids)))
        table.add_row(
            "length of the mean path \\[m]",
            f"{np.linalg.norm(np.diff(result.mean, axis=0), axis=1).sum():.3f}",
        )
        table.add_row("end point \\[m]", np.array2string(result.mean[-1], precision=3))
        table.add_row("spread, worst point \\[mm]", f"{1e3 * result.spread.max():.1f}")
        table.add_row("RMS_p to the mean, worst \\[mm]", f"{1e3 * result.rms_p.max():.1f}")
        table.add_row(
            "heading turns \\[deg]", ", ".join(f"{np.degrees(a):.1f}" for a in result.angles)
        )
        table.add_row("wrote", str(path))
        console.print(table)

    app.add_typer(motions, name="motions")


def _summary_extract(ex: Any, stored: Any, files: list[Path]) -> None:
    import numpy as np
    from rich.table import Table

    d = ex.diagnostics
    table = Table(title=f"extracted {stored.motion} {stored.object} → {stored.id}")
    table.add_column("step")
    table.add_column("frames", justify="right")
    table.add_row("frames in the recording", str(d.frames))
    table.add_row("removed: no hand box", str(len(d.removed["no_box"])))
    table.add_row("removed: blind area (no valid depth)", str(len(d.removed["blind_area"])))
    table.add_row("removed: depth jump", str(len(d.removed["depth_jump"])))
    table.add_row("kept", str(len(d.kept_frames)))
    table.add_row("start point (base frame) \\[m]", np.array2string(ex.start, precision=3))
    table.add_row(
        "end point (interaction frame) \\[m]", np.array2string(ex.trajectory[-1], precision=3)
    )
    for p in files:
        table.add_row("wrote", str(p))
    console.print(table)
