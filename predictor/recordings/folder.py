"""Recording folders: ``depth/*.png`` (16-bit), optional ``color/*.png``, ``intrinsics.json``,
``camera_pose.json`` and ``timestamps.txt`` (the layout :mod:`predictor.recordings` describes)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

from predictor.atomic import atomic_write
from predictor.camera.intrinsics import Intrinsics
from predictor.camera.pose import as_pose_matrix
from predictor.errors import RecordingError
from predictor.recordings.files import (
    DEFAULT_DEPTH_SCALE,
    check_budget,
    image_pixels,
    intrinsics_from,
    read_json,
    read_png,
)
from predictor.recordings.frames import Recording

__all__ = ["load_folder", "save_folder"]

_COLOUR_DIRS = ("color", "colour", "rgb")


def load_folder(root: Path, intrinsics: Intrinsics | None) -> Recording:
    """Read a recording folder; ``intrinsics`` overrides its ``intrinsics.json``."""
    depth_dir = root / "depth"
    depth_files = sorted(depth_dir.glob("*.png")) if depth_dir.is_dir() else []
    if not depth_files:
        raise RecordingError(
            f"recording {str(root)!r} has no depth/*.png frames; a recording folder holds "
            "depth/ (16-bit PNGs) and intrinsics.json"
        )
    scale: float | None = None
    if intrinsics is None:
        ipath = root / "intrinsics.json"
        if not ipath.is_file():
            raise RecordingError(
                f"recording {str(root)!r} has no intrinsics.json; write the depth camera's "
                "intrinsics there or pass them (--intrinsics FILE)"
            )
        intrinsics, scale = intrinsics_from(read_json(ipath), str(ipath))
    elif (root / "intrinsics.json").is_file():
        _, scale = intrinsics_from(read_json(root / "intrinsics.json"), str(root))
    colour_files: list[Path] = []
    for name in _COLOUR_DIRS:
        if (root / name).is_dir():
            colour_files = sorted((root / name).glob("*.png")) + sorted((root / name).glob("*.jpg"))
            break
    px = image_pixels(depth_files[0])
    check_budget(str(root), px * (2 * len(depth_files) + 3 * len(colour_files)))
    frames = []
    for f in depth_files:
        img = read_png(f)
        if img.ndim != 2:
            raise RecordingError(
                f"depth frame {str(f)!r} is not a single-channel 16-bit PNG (got shape "
                f"{img.shape}); save depth as uint16 (e.g. cv2.imwrite of a uint16 array)"
            )
        if frames and img.shape != frames[0].shape:
            raise RecordingError(
                f"depth frame {str(f)!r} is {img.shape}, the first is {frames[0].shape}"
            )
        frames.append(img)
    color = None
    for name in _COLOUR_DIRS:
        cdir = root / name
        if cdir.is_dir():
            cfiles = sorted(cdir.glob("*.png")) + sorted(cdir.glob("*.jpg"))
            if cfiles:
                if len(cfiles) != len(depth_files):
                    raise RecordingError(
                        f"recording {str(root)!r}: {len(cfiles)} colour frames in {name}/ but "
                        f"{len(depth_files)} depth frames; they must pair one to one"
                    )
                color = np.stack([read_png(f) for f in cfiles])
            break
    pose = None
    if (root / "camera_pose.json").is_file():
        pose = as_pose_matrix(read_json(root / "camera_pose.json"), str(root / "camera_pose.json"))
    timestamps = None
    if (root / "timestamps.txt").is_file():
        try:
            timestamps = np.loadtxt(root / "timestamps.txt", dtype=float, ndmin=1)
        except ValueError as exc:
            raise RecordingError(
                f"{root / 'timestamps.txt'}: not one number a line ({exc})"
            ) from exc
    return Recording(
        depth=np.stack(frames),
        depth_scale=DEFAULT_DEPTH_SCALE if scale is None else scale,
        intrinsics=intrinsics,
        color=color,
        camera_pose=pose,
        timestamps=timestamps,
        source=str(root),
    )


def save_folder(recording: Recording, p: Path, intr: dict) -> None:
    """Write ``recording`` as a folder at ``p`` (integer depth only), ``intr`` its intrinsics
    JSON with the depth scale."""
    if not np.issubdtype(recording.depth.dtype, np.integer):
        raise RecordingError("a recording folder stores 16-bit depth; save float depth as .npz")
    p.mkdir(parents=True, exist_ok=True)
    (p / "depth").mkdir(exist_ok=True)
    for i, frame in enumerate(recording.depth):
        atomic_write(
            p / "depth" / f"{i:06d}.png",
            lambda tmp, fr=frame: Image.fromarray(fr.astype(np.uint16)).save(tmp, format="PNG"),
        )
    if recording.color is not None:
        (p / "color").mkdir(exist_ok=True)
        for i, frame in enumerate(recording.color):
            atomic_write(
                p / "color" / f"{i:06d}.png",
                lambda tmp, fr=frame: Image.fromarray(fr).save(tmp, format="PNG"),
            )
    atomic_write(p / "intrinsics.json", lambda tmp: tmp.write_text(json.dumps(intr, indent=2)))
    if recording.camera_pose is not None:
        pose = {"matrix": np.asarray(recording.camera_pose).tolist()}
        atomic_write(p / "camera_pose.json", lambda tmp: tmp.write_text(json.dumps(pose, indent=2)))
    if recording.timestamps is not None:
        atomic_write(p / "timestamps.txt", lambda tmp: np.savetxt(tmp, recording.timestamps))
