"""The :class:`Recording`: depth frames, optional colour frames, the camera that took them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from predictor.camera.intrinsics import Intrinsics
from predictor.camera.pose import as_pose_matrix
from predictor.errors import IntrinsicsMismatchError, RecordingError

__all__ = ["Recording"]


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
