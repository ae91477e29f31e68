"""RGB-D recordings of a demonstration and the hand boxes found in them (torch-free).

A recording is a sequence of ``T`` depth frames (and, optionally, colour frames) from one camera,
with its intrinsics and, where known, the camera's pose in the robot base frame. Two forms are
read by :func:`load_recording`:

**A folder**::

    REC/
        intrinsics.json     # predictor.camera.Intrinsics JSON (RealSense spellings accepted),
                            # plus optional "depth_scale" [m per unit] (default 0.001)
        camera_pose.json    # optional: the camera in the robot base frame,
                            # {"position": [x, y, z] [m], "quaternion": [x, y, z, w]} or
                            # {"matrix": 4×4}
        depth/*.png         # 16-bit depth PNGs, raw units × depth_scale = z [m]; 0 = no value
        color/*.png         # optional 8-bit RGB PNGs (``rgb/`` or ``colour/`` also accepted)
        timestamps.txt      # optional: one time [s] per frame

    Frames are taken in file-name order; frame ``i`` is the ``i``-th depth file (0-based), and
    colour frame ``i`` pairs with it (both folders must hold the same number of files).

**A .npz** with ``depth`` (T, H, W) (uint16 raw units, or float metres), optional ``color``
(T, H, W, 3) uint8, ``intrinsics`` (the JSON text), optional ``depth_scale``, ``camera_pose``
(4×4) and ``timestamps`` (T,).

**A rosbag2 bag** (sqlite3 or MCAP storage; see :mod:`predictor.rosbag`): a bag folder (with
``metadata.yaml``) or a single ``.mcap`` file, holding a depth topic (``sensor_msgs/msg/Image``,
``16UC1`` / ``mono16`` millimetres or ``32FC1`` metres; picked automatically when it is the
only one), optionally a colour topic (``rgb8`` / ``bgr8``) and a ``sensor_msgs/msg/CameraInfo``
topic (the intrinsics). Frame ``i`` is the ``i``-th depth message in recording order;
timestamps are the header stamps; a ``camera_pose.json`` in the bag folder is read too.

Hand boxes (:func:`load_hand_boxes`) are ``(frame, x1, y1, x2, y2, score)`` rows in pixel edge
coordinates (a detector's convention: the top-left corner of pixel (0, 0) is (0, 0)), from a
CSV file with that header (``score`` optional, default 1) or a JSON file holding a list of
such objects (or ``{"boxes": [...]}``). A frame may have several boxes (two hands); the
extraction keeps the best-scoring one per frame.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from predictor.atomic import atomic_write
from predictor.camera import Intrinsics
from predictor.errors import (
    HandBoxesError,
    IntrinsicsMismatchError,
    PredictionError,
    RecordingError,
)

__all__ = [
    "DEFAULT_DEPTH_SCALE",
    "HandBoxes",
    "Recording",
    "as_pose_matrix",
    "load_hand_boxes",
    "load_recording",
    "save_hand_boxes",
    "save_recording",
]

logger = logging.getLogger(__name__)

DEFAULT_DEPTH_SCALE = 0.001
"""Metres per raw depth unit when a recording does not say (RealSense's default, millimetres)."""

_COLOUR_DIRS = ("color", "colour", "rgb")

MAX_RECORDING_BYTES = 2 << 30
"""Largest recording read [bytes of raw frames, depth and colour together]: checked from the
image headers / the .npz array headers before anything is decoded (a recording of 30 s at
30 fps, 1280×720 depth, is 1.7 GB). Split or downsample longer ones."""

MAX_IMAGE_SIDE = 16384
"""Largest side [px] of a recorded frame."""


def as_pose_matrix(pose: Any, what: str = "camera_pose") -> np.ndarray:
    """A 4×4 homogeneous matrix (new array) from a ``pinocchio.SE3``, a 4×4 array or a JSON dict
    (``position`` + ``quaternion`` (x, y, z, w), or ``matrix``); the rotation is checked."""
    try:
        return _pose_matrix(pose, what)
    except (TypeError, ValueError) as exc:  # text, None or ragged lists where numbers belong
        raise RecordingError(
            f"{what}: not numbers ({exc}); give position [x, y, z] [m] and quaternion "
            "[x, y, z, w], or a 4×4 matrix"
        ) from exc


def _pose_matrix(pose: Any, what: str) -> np.ndarray:
    if isinstance(pose, Mapping):
        if "matrix" in pose:
            m = np.asarray(pose["matrix"], dtype=float)
        else:
            try:
                p = np.asarray(pose["position"], dtype=float).reshape(3)
                q = np.asarray(pose["quaternion"], dtype=float).reshape(4)
            except (KeyError, ValueError) as exc:
                raise RecordingError(
                    f"{what}: give position [x, y, z] [m] and quaternion [x, y, z, w], or a 4×4 "
                    "matrix"
                ) from exc
            norm = float(np.linalg.norm(q))
            if not math.isfinite(norm) or abs(norm - 1.0) > 1e-6:
                raise RecordingError(
                    f"{what}: quaternion {q.tolist()} has norm {norm:.9g}; write a unit "
                    "quaternion (x, y, z, w)"
                )
            x, y, z, w = q
            rot = np.array(
                [
                    [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
                ]
            )
            m = np.eye(4)
            m[:3, :3] = rot
            m[:3, 3] = p
    elif hasattr(pose, "homogeneous"):
        m = np.array(pose.homogeneous, dtype=float)
    else:
        m = np.array(pose, dtype=float)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise RecordingError(
            f"{what} must be a 4×4 finite matrix or a pinocchio.SE3, got {m.shape}"
        )
    r = m[:3, :3]
    ortho = float(np.abs(r.T @ r - np.eye(3)).max())
    det = float(np.linalg.det(r))
    if ortho > 1e-6 or abs(det - 1.0) > 1e-6 or not np.allclose(m[3], [0, 0, 0, 1]):
        raise RecordingError(
            f"{what} is not a rigid transform (|RᵀR − I|max = {ortho:.3g}, det = {det:.6g}); "
            "give the camera frame's pose in the robot base frame"
        )
    return m


@dataclass(frozen=True, eq=False)
class Recording:
    """A demonstration recording: depth frames, optional colour frames, the camera.

    Attributes:
        depth: ``(T, H, W)`` raw depth (read-only), integer units × ``depth_scale`` = z [m]
            (or float metres with ``depth_scale = 1``); 0 = no value.
        depth_scale: metres per raw unit.
        intrinsics: the depth camera's (the colour frames are taken as registered to it).
        color: ``(T, H, W, 3)`` uint8 RGB, or ``None``.
        camera_pose: 4×4 camera frame in the robot base frame, or ``None`` if not recorded.
        timestamps: ``(T,)`` [s] increasing, or ``None`` (frames are then equally spaced).
        source: where it was read from (for messages).
    """

    depth: np.ndarray
    depth_scale: float
    intrinsics: Intrinsics
    color: np.ndarray | None = None
    camera_pose: np.ndarray | None = None
    timestamps: np.ndarray | None = None
    source: str = "<memory>"

    def __post_init__(self) -> None:
        d = np.array(self.depth)
        if d.ndim != 3 or d.shape[0] < 1:
            raise RecordingError(f"{self.source}: depth must be (T, H, W), got shape {d.shape}")
        if not (np.issubdtype(d.dtype, np.integer) or np.issubdtype(d.dtype, np.floating)):
            raise RecordingError(f"{self.source}: depth has dtype {d.dtype}; give numbers")
        d.setflags(write=False)
        object.__setattr__(self, "depth", d)
        scale = float(self.depth_scale)
        if not (math.isfinite(scale) and scale > 0):
            raise RecordingError(f"{self.source}: depth_scale={self.depth_scale!r} must be > 0")
        object.__setattr__(self, "depth_scale", scale)
        if not isinstance(self.intrinsics, Intrinsics):
            raise RecordingError(f"{self.source}: intrinsics must be a predictor.camera.Intrinsics")
        h, w = d.shape[1:]
        if self.intrinsics.shape != (h, w):
            raise IntrinsicsMismatchError(
                f"{self.source}: the frames are {w}×{h} px but the intrinsics are for "
                f"{self.intrinsics.width}×{self.intrinsics.height}; use the depth stream's "
                "intrinsics (or Intrinsics.scaled(width, height) if the frames were resized)"
            )
        if self.color is not None:
            c = np.array(self.color)
            if c.shape != (*d.shape, 3) or c.dtype != np.uint8:
                raise RecordingError(
                    f"{self.source}: color must be {(*d.shape, 3)} uint8 like the depth frames, "
                    f"got {c.shape} {c.dtype}"
                )
            c.setflags(write=False)
            object.__setattr__(self, "color", c)
        if self.camera_pose is not None:
            m = as_pose_matrix(self.camera_pose, f"{self.source}: camera_pose")
            m.setflags(write=False)
            object.__setattr__(self, "camera_pose", m)
        if self.timestamps is not None:
            t = np.array(self.timestamps, dtype=float).reshape(-1)
            if t.shape != (d.shape[0],) or not np.isfinite(t).all() or np.any(np.diff(t) <= 0):
                raise RecordingError(
                    f"{self.source}: timestamps must be {d.shape[0]} increasing times [s], got "
                    f"{t.shape[0]} values"
                )
            t.setflags(write=False)
            object.__setattr__(self, "timestamps", t)

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return int(self.depth.shape[0])

    @property
    def times(self) -> np.ndarray:
        """``(T,)`` frame times [s] (timestamps, else the frame index)."""
        if self.timestamps is not None:
            return np.array(self.timestamps)
        return np.arange(self.n_frames, dtype=float)

    def depth_metres(self, frame: int) -> np.ndarray:
        """Depth frame ``frame`` as float metres (a new array)."""
        return self.depth[frame].astype(float) * self.depth_scale


# ------------------------------------------------------------------------- reading and writing


def load_recording(
    path: str | os.PathLike[str],
    intrinsics: Intrinsics | None = None,
    *,
    depth_topic: str | None = None,
    color_topic: str | None = None,
    info_topic: str | None = None,
) -> Recording:
    """Read a recording folder, ``.npz`` or rosbag2 bag (see the module docstring).

    ``intrinsics`` overrides the recording's own (then ``intrinsics.json`` may be absent, or a
    bag need not hold a CameraInfo topic). ``depth_topic``, ``color_topic`` and ``info_topic``
    choose a bag's topics (:mod:`predictor.rosbag`); they apply to bags only.
    """
    from predictor.rosbag import is_rosbag, load_rosbag

    p = Path(path)
    topics = {"depth_topic": depth_topic, "color_topic": color_topic, "info_topic": info_topic}
    try:
        if is_rosbag(p):
            return load_rosbag(p, intrinsics, **topics)
        given = [k for k, v in topics.items() if v is not None]
        if given:
            flags = ", ".join("--" + k.replace("_", "-") for k in given)
            raise RecordingError(
                f"recording {str(p)!r} is not a rosbag2 bag (a folder with metadata.yaml, or "
                f"an .mcap file); {flags} apply to bags only: leave them out"
            )
        if p.is_dir():
            return _load_folder(p, intrinsics)
        if p.suffix == ".npz" and p.is_file():
            return _load_npz(p, intrinsics)
    except MemoryError as exc:
        raise RecordingError(
            f"recording {str(p)!r} does not fit in memory ({exc}); split it into shorter "
            "recordings or downsample its frames"
        ) from exc
    if not p.exists():
        raise RecordingError(f"recording {str(p)!r} does not exist")
    if p.suffix.lower() == ".db3" and (p.parent / "metadata.yaml").is_file():
        raise RecordingError(
            f"recording {str(p)!r} is one file of a rosbag2 bag; give the bag folder "
            f"{str(p.parent)!r} (with its metadata.yaml)"
        )
    raise RecordingError(
        f"recording {str(p)!r} is neither a folder (depth/*.png + intrinsics.json), a .npz nor "
        "a rosbag2 bag (a folder with metadata.yaml, or an .mcap file)"
    )


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RecordingError(f"cannot read {str(path)!r}: {exc}") from exc


def _intrinsics_from(data: Any, where: str) -> tuple[Intrinsics, float | None]:
    if isinstance(data, (str, bytes)):
        try:
            data = json.loads(data)
        except json.JSONDecodeError as exc:
            raise RecordingError(f"{where}: intrinsics JSON does not parse: {exc}") from exc
    if not isinstance(data, Mapping):
        raise RecordingError(f"{where}: intrinsics must be a JSON object")
    scale = data.get("depth_scale")
    fields = {k: v for k, v in data.items() if k != "depth_scale"}
    try:
        intrinsics = Intrinsics.from_json(fields)
    except PredictionError as exc:
        raise RecordingError(f"{where}: {exc}") from exc
    return intrinsics, None if scale is None else _scalar(scale, where, "depth_scale")


def _scalar(value: Any, where: str, key: str) -> float:
    """One number (a JSON number or a 0-d / 1-element array), else a RecordingError."""
    try:
        arr = np.asarray(value, dtype=float)
        if arr.size != 1 or isinstance(value, bool):
            raise ValueError(f"{arr.size} values")
        return float(arr.reshape(()))
    except (TypeError, ValueError) as exc:
        raise RecordingError(
            f"{where}: {key} {value!r} is not one number [m per raw depth unit] ({exc})"[:400]
        ) from exc


def _read_png(path: Path) -> np.ndarray:
    from PIL import Image

    try:
        with Image.open(path) as im:
            _check_side(path, im.size)
            if im.mode in ("I;16", "I;16B", "I;16L", "I"):
                return np.array(im).astype(np.uint16)
            return np.array(im.convert("RGB"))
    except (OSError, Image.DecompressionBombError) as exc:
        raise RecordingError(f"cannot read image {str(path)!r}: {exc}") from exc


def _check_side(path: Path, size: tuple[int, int]) -> None:
    w, h = size
    if not (0 < w <= MAX_IMAGE_SIDE and 0 < h <= MAX_IMAGE_SIDE):
        raise RecordingError(
            f"image {str(path)!r} declares {w}×{h} px; a recorded frame has sides of 1.."
            f"{MAX_IMAGE_SIDE} px"
        )


def _image_pixels(path: Path) -> int:
    """Pixels of an image file from its header (nothing decoded)."""
    from PIL import Image

    try:
        with Image.open(path) as im:
            _check_side(path, im.size)
            return int(im.size[0]) * int(im.size[1])
    except (OSError, Image.DecompressionBombError) as exc:
        raise RecordingError(f"cannot read image {str(path)!r}: {exc}") from exc


def _check_budget(where: str, nbytes: int) -> None:
    if nbytes > MAX_RECORDING_BYTES:
        raise RecordingError(
            f"recording {where!r} holds {nbytes / 2**30:.3g} GiB of raw frames, more than the "
            f"{MAX_RECORDING_BYTES >> 30} GiB irmt extract reads at once; split it into shorter "
            "recordings or downsample its frames"
        )


def _load_folder(root: Path, intrinsics: Intrinsics | None) -> Recording:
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
        intrinsics, scale = _intrinsics_from(_read_json(ipath), str(ipath))
    elif (root / "intrinsics.json").is_file():
        _, scale = _intrinsics_from(_read_json(root / "intrinsics.json"), str(root))
    colour_files: list[Path] = []
    for name in _COLOUR_DIRS:
        if (root / name).is_dir():
            colour_files = sorted((root / name).glob("*.png")) + sorted((root / name).glob("*.jpg"))
            break
    px = _image_pixels(depth_files[0])
    _check_budget(str(root), px * (2 * len(depth_files) + 3 * len(colour_files)))
    frames = []
    for f in depth_files:
        img = _read_png(f)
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
                color = np.stack([_read_png(f) for f in cfiles])
            break
    pose = None
    if (root / "camera_pose.json").is_file():
        pose = as_pose_matrix(_read_json(root / "camera_pose.json"), str(root / "camera_pose.json"))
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


def _npz_sizes(path: Path) -> dict[str, int]:
    """Bytes of each array of an .npz, from the array headers (nothing decompressed)."""
    import zipfile

    sizes: dict[str, int] = {}
    with zipfile.ZipFile(path) as z:
        for info in z.infolist():
            if not info.filename.endswith(".npy"):
                continue
            with z.open(info) as f:
                version = np.lib.format.read_magic(f)
                read = (
                    np.lib.format.read_array_header_1_0
                    if version == (1, 0)
                    else np.lib.format.read_array_header_2_0
                )
                shape, _, dtype = read(f)
            sizes[info.filename[:-4]] = int(np.prod(shape, dtype=object)) * dtype.itemsize
    return sizes


def _load_npz(path: Path, intrinsics: Intrinsics | None) -> Recording:
    import zipfile
    import zlib

    if not zipfile.is_zipfile(path):
        raise RecordingError(
            f"cannot read recording {str(path)!r}: not an .npz (a zip of .npy arrays, "
            "numpy.savez); truncated, or another format"
        )
    try:
        sizes = _npz_sizes(path)
        _check_budget(str(path), sum(sizes.values()))
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
        raise RecordingError(f"cannot read recording {str(path)!r}: {exc}") from exc
    if "depth" not in arrays:
        raise RecordingError(
            f"{str(path)!r} has no 'depth' array (T, H, W); it holds {sorted(arrays)}"
        )
    depth = arrays["depth"]
    scale = None
    if intrinsics is None:
        if "intrinsics" not in arrays:
            raise RecordingError(
                f"{str(path)!r} has no 'intrinsics' (the JSON text); add it or pass intrinsics"
            )
        intrinsics, scale = _intrinsics_from(str(arrays["intrinsics"]), str(path))
    if "depth_scale" in arrays:
        scale = _scalar(arrays["depth_scale"], str(path), "depth_scale")
    for key in ("timestamps", "camera_pose", "color"):
        if key in arrays and not np.issubdtype(arrays[key].dtype, np.number):
            raise RecordingError(
                f"{str(path)!r}: {key!r} has dtype {arrays[key].dtype}; it must hold numbers"
            )
    if scale is None:
        scale = DEFAULT_DEPTH_SCALE if np.issubdtype(depth.dtype, np.integer) else 1.0
    return Recording(
        depth=depth,
        depth_scale=scale,
        intrinsics=intrinsics,
        color=arrays.get("color"),
        camera_pose=arrays.get("camera_pose"),
        timestamps=arrays.get("timestamps"),
        source=str(path),
    )


def _atomic(path: Path, write: Callable[[Path], None]) -> None:
    atomic_write(path, write)


def save_recording(recording: Recording, path: str | os.PathLike[str]) -> Path:
    """Write ``recording`` as a ``.npz`` (path ends with ``.npz``) or a folder (otherwise),
    in the forms :func:`load_recording` reads. Depth is written as uint16 raw units when it is
    integer, else as float metres (``.npz`` only: a folder needs integer depth)."""
    p = Path(path)
    intr = dict(recording.intrinsics.to_json(), depth_scale=recording.depth_scale)
    if p.suffix == ".npz":
        arrays: dict[str, Any] = {
            "depth": recording.depth,
            "depth_scale": np.float64(recording.depth_scale),
            "intrinsics": np.array(json.dumps(intr)),
        }
        for key in ("color", "camera_pose", "timestamps"):
            value = getattr(recording, key)
            if value is not None:
                arrays[key] = value

        def write(tmp: Path) -> None:
            with open(tmp, "wb") as f:
                np.savez_compressed(f, **arrays)

        _atomic(p, write)
        return p
    from PIL import Image

    if not np.issubdtype(recording.depth.dtype, np.integer):
        raise RecordingError("a recording folder stores 16-bit depth; save float depth as .npz")
    p.mkdir(parents=True, exist_ok=True)
    (p / "depth").mkdir(exist_ok=True)
    for i, frame in enumerate(recording.depth):
        _atomic(
            p / "depth" / f"{i:06d}.png",
            lambda tmp, fr=frame: Image.fromarray(fr.astype(np.uint16)).save(tmp, format="PNG"),
        )
    if recording.color is not None:
        (p / "color").mkdir(exist_ok=True)
        for i, frame in enumerate(recording.color):
            _atomic(
                p / "color" / f"{i:06d}.png",
                lambda tmp, fr=frame: Image.fromarray(fr).save(tmp, format="PNG"),
            )
    _atomic(p / "intrinsics.json", lambda tmp: tmp.write_text(json.dumps(intr, indent=2)))
    if recording.camera_pose is not None:
        pose = {"matrix": np.asarray(recording.camera_pose).tolist()}
        _atomic(p / "camera_pose.json", lambda tmp: tmp.write_text(json.dumps(pose, indent=2)))
    if recording.timestamps is not None:
        _atomic(p / "timestamps.txt", lambda tmp: np.savetxt(tmp, recording.timestamps))
    return p


# ------------------------------------------------------------------------- hand boxes


@dataclass(frozen=True, eq=False)
class HandBoxes:
    """Hand detections: one row per box.

    Attributes:
        frames: ``(K,)`` int frame indices (0-based, into the recording).
        boxes: ``(K, 4)`` ``(x1, y1, x2, y2)`` [px, edge coordinates].
        scores: ``(K,)`` detection scores (1 when the file gives none).
    """

    frames: np.ndarray
    boxes: np.ndarray
    scores: np.ndarray

    def __post_init__(self) -> None:
        f = np.array(self.frames).reshape(-1)
        b = (
            np.array(self.boxes, dtype=float).reshape(-1, 4)
            if np.size(self.boxes)
            else np.zeros((0, 4))
        )
        s = np.array(self.scores, dtype=float).reshape(-1)
        if not (len(f) == len(b) == len(s)):
            raise HandBoxesError(
                f"hand boxes: {len(f)} frames, {len(b)} boxes and {len(s)} scores; one each a row"
            )
        if len(f) and (not np.issubdtype(f.dtype, np.integer) and not np.all(f == np.round(f))):
            raise HandBoxesError("hand boxes: frame numbers must be whole numbers")
        f = f.astype(np.int64)
        if np.any(f < 0):
            raise HandBoxesError(
                f"hand boxes: negative frame numbers {sorted(set(f[f < 0].tolist()))[:5]}"
            )
        if not np.isfinite(b).all() or not np.isfinite(s).all():
            raise HandBoxesError("hand boxes: a box or score is not finite")
        bad = np.flatnonzero(~((b[:, 2] > b[:, 0]) & (b[:, 3] > b[:, 1])))
        if bad.size:
            i = int(bad[0])
            raise HandBoxesError(
                f"hand box of frame {int(f[i])} is {b[i].tolist()}: it is (x1, y1, x2, y2) with "
                "x2 > x1 and y2 > y1"
            )
        for arr in (f, b, s):
            arr.setflags(write=False)
        object.__setattr__(self, "frames", f)
        object.__setattr__(self, "boxes", b)
        object.__setattr__(self, "scores", s)

    @classmethod
    def from_rows(cls, rows: Sequence[Sequence[float]]) -> HandBoxes:
        """From ``(frame, x1, y1, x2, y2[, score])`` rows."""
        frames, boxes, scores = [], [], []
        for row in rows:
            if len(row) not in (5, 6):
                raise HandBoxesError(
                    f"hand box row {list(row)!r}: expected frame, x1, y1, x2, y2[, score]"
                )
            frames.append(row[0])
            boxes.append(row[1:5])
            scores.append(row[5] if len(row) == 6 else 1.0)
        return cls(
            np.asarray(frames), np.asarray(boxes, dtype=float), np.asarray(scores, dtype=float)
        )

    def __len__(self) -> int:
        return len(self.frames)

    def best_per_frame(self, n_frames: int, min_score: float = 0.0) -> np.ndarray:
        """``(n_frames, 4)`` boxes, the best-scoring one of each frame at or above ``min_score``;
        NaN rows for frames without one. Raises :class:`HandBoxesError` for boxes of frames
        the recording does not have."""
        outside = self.frames >= n_frames
        if outside.any():
            bad = sorted(set(self.frames[outside].tolist()))
            raise HandBoxesError(
                f"hand boxes name frame(s) {bad[:10]}{' …' if len(bad) > 10 else ''} but the "
                f"recording has {n_frames} frames (0–{n_frames - 1}); the boxes belong to "
                "another recording, or the frame numbers are 1-based"
            )
        out = np.full((n_frames, 4), np.nan)
        best = np.full(n_frames, -np.inf)
        for f, b, s in zip(self.frames, self.boxes, self.scores, strict=True):
            if s >= min_score and s > best[f]:
                best[f] = s
                out[f] = b
        return out


_BOX_KEYS = ("frame", "x1", "y1", "x2", "y2")


def load_hand_boxes(path: str | os.PathLike[str]) -> HandBoxes:
    """Read hand boxes from a ``.csv`` (header ``frame,x1,y1,x2,y2[,score]``) or ``.json`` file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise HandBoxesError(f"cannot read hand boxes {str(p)!r}: {exc.strerror}") from exc
    if p.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise HandBoxesError(f"{p}: not valid JSON ({exc})") from exc
        if isinstance(data, Mapping):
            data = data.get("boxes")
        if not isinstance(data, list):
            raise HandBoxesError(f'{p}: expected a list of boxes or {{"boxes": [...]}}')
        rows = []
        for i, item in enumerate(data):
            if isinstance(item, Mapping):
                missing = [k for k in _BOX_KEYS if k not in item]
                if missing:
                    raise HandBoxesError(f"{p}: box {i} lacks {missing}")
                rows.append([item[k] for k in _BOX_KEYS] + [item.get("score", 1.0)])
            elif isinstance(item, Sequence) and len(item) in (5, 6):
                rows.append(list(item))
            else:
                raise HandBoxesError(
                    f"{p}: box {i} is {item!r}; give {{frame, x1, y1, x2, y2, score}}"
                )
        try:
            return HandBoxes.from_rows([[float(v) for v in r] for r in rows])
        except (TypeError, ValueError) as exc:
            raise HandBoxesError(f"{p}: a box value is not a number ({exc})") from exc
    if p.suffix.lower() == ".csv":
        reader = csv.DictReader(io.StringIO(text))
        header = [h.strip().lower() for h in (reader.fieldnames or [])]
        missing = [k for k in _BOX_KEYS if k not in header]
        if missing:
            raise HandBoxesError(
                f"{p}: the CSV header lacks {missing}; it must name frame,x1,y1,x2,y2[,score]"
            )
        rows = []
        for lineno, raw in enumerate(reader, start=2):
            row = {k.strip().lower(): v for k, v in raw.items() if k is not None}
            try:
                values = [float(row[k]) for k in _BOX_KEYS]
                score = row.get("score")
                values.append(float(score) if score not in (None, "") else 1.0)
            except (TypeError, ValueError) as exc:
                raise HandBoxesError(f"{p}:{lineno}: not a number ({exc})") from exc
            rows.append(values)
        return HandBoxes.from_rows(rows)
    raise HandBoxesError(f"hand boxes {str(p)!r}: use a .csv or .json file")


def save_hand_boxes(boxes: HandBoxes, path: str | os.PathLike[str]) -> Path:
    """Write ``boxes`` as CSV (``.csv``) or JSON (``.json``), atomically."""
    p = Path(path)
    rows = [
        [int(f), *(float(v) for v in b), float(s)]
        for f, b, s in zip(boxes.frames, boxes.boxes, boxes.scores, strict=True)
    ]
    if p.suffix.lower() == ".json":
        text = json.dumps(
            [dict(zip((*_BOX_KEYS, "score"), r, strict=True)) for r in rows], indent=1
        )
    elif p.suffix.lower() == ".csv":
        text = "frame,x1,y1,x2,y2,score\n" + "".join(
            ",".join(repr(v) for v in r) + "\n" for r in rows
        )
    else:
        raise HandBoxesError(f"hand boxes {str(p)!r}: use a .csv or .json file")
    _atomic(p, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return p
