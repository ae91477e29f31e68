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

**A rosbag2 bag** (sqlite3 or MCAP storage; see :mod:`predictor.recordings.rosbag`): a bag folder
(with ``metadata.yaml``) or a single ``.mcap`` file, holding a depth topic
(``sensor_msgs/msg/Image``, ``16UC1`` / ``mono16`` millimetres or ``32FC1`` metres; picked
automatically when it is the only one), optionally a colour topic (``rgb8`` / ``bgr8``) and a
``sensor_msgs/msg/CameraInfo`` topic (the intrinsics). Frame ``i`` is the ``i``-th depth message
in recording order; timestamps are the header stamps; a ``camera_pose.json`` in the bag folder is
read too.

Each form has its reader (:mod:`predictor.recordings.folder`, :mod:`predictor.recordings.npz`,
:mod:`predictor.recordings.rosbag`); they share the limits and the intrinsics JSON of
:mod:`predictor.recordings.files`. This module picks the reader and re-exports the
:class:`Recording` (:mod:`predictor.recordings.frames`), the camera pose
(:mod:`predictor.camera.pose`) and the hand boxes (:mod:`predictor.recordings.hand_boxes`).

Hand boxes (:func:`load_hand_boxes`) are ``(frame, x1, y1, x2, y2, score)`` rows in pixel edge
coordinates (a detector's convention: the top-left corner of pixel (0, 0) is (0, 0)), from a
CSV file with that header (``score`` optional, default 1) or a JSON file holding a list of
such objects (or ``{"boxes": [...]}``). A frame may have several boxes (two hands); the
extraction keeps the best-scoring one per frame.
"""

from __future__ import annotations

import os
from pathlib import Path

from predictor.camera.intrinsics import Intrinsics
from predictor.camera.pose import as_pose_matrix
from predictor.errors import RecordingError
from predictor.recordings.files import DEFAULT_DEPTH_SCALE
from predictor.recordings.folder import load_folder, save_folder
from predictor.recordings.frames import Recording
from predictor.recordings.hand_boxes import HandBoxes, load_hand_boxes, save_hand_boxes
from predictor.recordings.npz import load_npz, save_npz
from predictor.recordings.rosbag import is_rosbag, load_rosbag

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
    choose a bag's topics (:mod:`predictor.recordings.rosbag`); they apply to bags only.
    """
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
            return load_folder(p, intrinsics)
        if p.suffix == ".npz" and p.is_file():
            return load_npz(p, intrinsics)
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


def save_recording(recording: Recording, path: str | os.PathLike[str]) -> Path:
    """Write ``recording`` as a ``.npz`` (path ends with ``.npz``) or a folder (otherwise),
    in the forms :func:`load_recording` reads. Depth is written as uint16 raw units when it is
    integer, else as float metres (``.npz`` only: a folder needs integer depth)."""
    p = Path(path)
    intr = dict(recording.intrinsics.to_json(), depth_scale=recording.depth_scale)
    if p.suffix == ".npz":
        save_npz(recording, p, intr)
        return p
    save_folder(recording, p, intr)
    return p
