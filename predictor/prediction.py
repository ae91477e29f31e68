"""The prediction contract: what any IRMT-Net (ours, the authors', another model) hands over.

A :class:`Prediction` holds the interaction-region heatmap R, the motion trajectory J and the
:class:`~predictor.command.Command` they answer. Its JSON form (schema ``irmt.prediction/1``)::

    {"schema": "irmt.prediction/1",
     "command": {"action": "open", "object": "drawer", "motion": "pull open"},
     "trajectory": [[x, y, z], ... 31 rows],    # [m], interaction frame, J[0] = 0
     "heatmap": [[...], ...] or null,           # H rows of W values >= 0
     "crop_box": [x1, y1, x2, y2] or null,      # [px] in the full image
     "image_size": [width, height] or null,     # [px]
     "source": "template"}

Heatmap coordinates: cell (row v, column u) covers the image rectangle
``[x1 + u*sx, x1 + (u+1)*sx) x [y1 + v*sy, y1 + (v+1)*sy)`` with ``sx = (x2-x1)/W``,
``sy = (y2-y1)/H``; ``crop_box`` is in continuous pixel coordinates (the top-left corner of
pixel (0, 0) is (0, 0)). ``crop_box = None`` means the heatmap covers the whole image
(``(0, 0, width, height)``; without ``image_size`` the heatmap *is* the image).
:meth:`Prediction.heatmap_to_image` applies this mapping.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from predictor import jsonfile
from predictor.atomic import atomic_write_text
from predictor.command import Command
from predictor.errors import (
    EmptyHeatmapError,
    InvalidPredictionError,
    PredictionError,
    PredictionFileError,
)

__all__ = [
    "MAX_HEATMAP_PIXELS",
    "MAX_TRAJECTORY_EXTENT",
    "PREDICTION_SCHEMA",
    "TRAJECTORY_POINTS",
    "Prediction",
    "max_heatmap_pixels",
]

PREDICTION_SCHEMA = "irmt.prediction/1"
TRAJECTORY_POINTS = 31
START_TOLERANCE = 1e-3  # [m] how far J[0] may be from 0

MAX_HEATMAP_PIXELS = 4096 * 4096
"""Largest heatmap accepted [cells], checked before any array is allocated; raise it with the
environment variable ``IRMT_MAX_HEATMAP_PIXELS`` (see :func:`max_heatmap_pixels`)."""

MAX_TRAJECTORY_EXTENT = 1000.0
"""[m] Largest coordinate a trajectory may hold: a human demonstration spans about a metre;
beyond this the file is in other units or broken (a robot's own reach is checked when planning).
"""

_TEXT_LIMIT = 200  # characters of command words / source kept


def max_heatmap_pixels() -> int:
    """The heatmap size cap [cells]: ``$IRMT_MAX_HEATMAP_PIXELS`` or :data:`MAX_HEATMAP_PIXELS`."""
    raw = os.environ.get("IRMT_MAX_HEATMAP_PIXELS", "")
    try:
        return max(1, int(raw)) if raw.strip() else MAX_HEATMAP_PIXELS
    except ValueError:
        return MAX_HEATMAP_PIXELS


def _checked_list(value: Any, path: str, ndim: int, shape: Any, max_size: int | None = None):
    """Validate nested JSON lists of numbers (paths like ``trajectory[3][1]``) before building
    an array: the shape (cheap, from the lengths) first, then every element."""
    dims = jsonfile.shape_of(value, path, InvalidPredictionError, ndim)
    if max_size is not None and len(dims) == ndim and math.prod(dims) > max_size:
        raise InvalidPredictionError(
            f"{path} has shape {dims} = {math.prod(dims):,} cells, more than the cap of"
            f" {max_size:,}; downsample it, or raise the cap with IRMT_MAX_HEATMAP_PIXELS"
        )
    if math.prod(dims) <= 100_000:  # small (a trajectory, a typical heatmap): every element
        jsonfile.numbers(value, path, InvalidPredictionError, ndim=ndim, shape=shape)
        return np.array(value, dtype=float)
    try:  # large: numpy reads a clean rectangular list at C speed (no dtype: "0.1" stays text)
        raw = np.array(value)
        ok_kind = raw.dtype.kind in "iuf"
        arr = raw.astype(float) if ok_kind else raw
        if (
            ok_kind
            and arr.ndim == ndim
            and (
                shape is None
                or all(w is None or g == w for g, w in zip(arr.shape, shape, strict=True))
            )
            and np.isfinite(arr).all()
        ):
            return arr
    except (TypeError, ValueError, OverflowError):
        pass
    jsonfile.numbers(value, path, InvalidPredictionError, ndim=ndim, shape=shape)
    raise InvalidPredictionError(f"{path}: not an array of numbers of shape {shape}")


def _refuse_complex(value: Any, what: str) -> None:
    """Raise on complex numbers: cast to float they would lose their imaginary part with only
    a numpy warning."""
    try:
        is_complex = np.iscomplexobj(value)
    except (TypeError, ValueError):  # ragged or odd: the float conversion names the problem
        return
    if is_complex:
        raise InvalidPredictionError(
            f"{what} holds complex numbers; give real numbers (take .real if every"
            " imaginary part is 0)"
        )


def _array(value: Any, what: str) -> np.ndarray:
    _refuse_complex(value, what)
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidPredictionError(f"{what} is not an array of numbers: {exc}") from exc
    return arr


@dataclass(frozen=True, eq=False)
class Prediction:
    """An interaction region and a motion trajectory for one command.

    Attributes:
        trajectory: (31, 3) [m] in the interaction frame (origin at the start point, x
            horizontal from the robot base towards the object, z up, y = z x x), relative to
            its first point: ``trajectory[0]`` is within 1 mm of 0. Read-only copy.
        command: The command it answers.
        heatmap: (H, W) interaction-region heatmap, finite, >= 0, not all zero; or ``None``.
            Read-only copy.
        crop_box: (x1, y1, x2, y2) [px] in the full image, the rectangle the heatmap covers;
            ``None``: the heatmap covers the whole image.
        image_size: (width, height) [px] of the full image, or ``None``.
        source: Free text naming what produced it ("template", "irmt-net:ckpt.pt", ...).

    Equality compares every field exactly (arrays element-wise).
    """

    trajectory: np.ndarray
    command: Command
    heatmap: np.ndarray | None = None
    crop_box: tuple[float, float, float, float] | None = None
    image_size: tuple[int, int] | None = None
    source: str = "unknown"

    def __post_init__(self) -> None:
        object.__setattr__(self, "trajectory", self._checked_trajectory())
        if not isinstance(self.command, Command):
            raise InvalidPredictionError(
                f"command must be a Command, got {self.command!r}; use Command.parse(text)"
            )
        if self.heatmap is not None:
            object.__setattr__(self, "heatmap", self._checked_heatmap())
        if self.crop_box is not None:
            if self.heatmap is None:
                raise InvalidPredictionError("crop_box given without a heatmap; drop one or both")
            _refuse_complex(self.crop_box, "crop_box")
            box = tuple(float(v) for v in np.asarray(self.crop_box, dtype=float).reshape(-1))
            if (
                len(box) != 4
                or not all(math.isfinite(v) for v in box)
                or box[2] <= box[0]
                or box[3] <= box[1]
            ):
                raise InvalidPredictionError(
                    f"crop_box must be finite (x1, y1, x2, y2) [px] with x2 > x1 and y2 > y1, "
                    f"got {self.crop_box!r}"
                )
            object.__setattr__(self, "crop_box", box)
        if self.image_size is not None:
            size = tuple(self.image_size)
            if len(size) != 2 or not all(
                isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v > 0 for v in size
            ):
                raise InvalidPredictionError(
                    f"image_size must be (width, height) positive integers [px], got "
                    f"{self.image_size!r}"
                )
            object.__setattr__(self, "image_size", (int(size[0]), int(size[1])))
        if not isinstance(self.source, str):
            raise InvalidPredictionError(f"source must be a string, got {self.source!r}")
        if len(self.source) > 10 * _TEXT_LIMIT:
            object.__setattr__(self, "source", self.source[: 10 * _TEXT_LIMIT])

    def _checked_trajectory(self) -> np.ndarray:
        """The trajectory as a read-only (31, 3) float array [m] starting at 0, or raise."""
        traj = _array(self.trajectory, "trajectory")
        if traj.shape != (TRAJECTORY_POINTS, 3):
            raise InvalidPredictionError(
                f"trajectory must have shape (31, 3) [m], got {traj.shape}; a prediction holds "
                "the 31 points after the start point"
            )
        if not np.all(np.isfinite(traj)):
            bad = np.argwhere(~np.isfinite(traj))[:, 0]
            raise InvalidPredictionError(
                f"trajectory holds NaN or inf at point(s) {sorted(set(bad.tolist()))}"
            )
        extent = float(np.abs(traj).max())
        if extent > MAX_TRAJECTORY_EXTENT:
            row = int(np.argmax(np.abs(traj).max(axis=1)))
            raise InvalidPredictionError(
                f"trajectory[{row}] = {traj[row].tolist()} lies {extent:.3g} m from the start;"
                f" a trajectory is in metres and spans about a metre (cap"
                f" {MAX_TRAJECTORY_EXTENT:g} m): check its units"
            )
        offset = float(np.linalg.norm(traj[0]))
        if offset > START_TOLERANCE:
            raise InvalidPredictionError(
                f"trajectory[0] = {traj[0].tolist()} is {offset * 1000:.1f} mm from 0 (more than "
                "1 mm); subtract the first point: trajectory - trajectory[0]"
            )
        traj.setflags(write=False)
        return traj

    def _checked_heatmap(self) -> np.ndarray:
        """The heatmap as a read-only non-empty (H, W) array >= 0 with a region, or raise."""
        cap = max_heatmap_pixels()
        size = getattr(self.heatmap, "size", None)
        if isinstance(size, (int, np.integer)) and size > cap:
            raise InvalidPredictionError(
                f"heatmap has {int(size):,} cells (shape {np.shape(self.heatmap)}), more than"
                f" the cap of {cap:,}; downsample it, or raise IRMT_MAX_HEATMAP_PIXELS"
            )
        if isinstance(self.heatmap, (list, tuple)):
            _checked_list(self.heatmap, "heatmap", 2, None, cap)
        heat = _array(self.heatmap, "heatmap")
        if heat.ndim != 2 or min(heat.shape) < 1:
            raise InvalidPredictionError(
                f"heatmap must be a non-empty 2-D (H, W) array, got shape {heat.shape}"
            )
        if not np.all(np.isfinite(heat)):
            raise InvalidPredictionError("heatmap holds NaN or inf")
        if heat.min() < 0:
            raise InvalidPredictionError(
                f"heatmap has negative values (min {heat.min():.3g}); a region heatmap is "
                ">= 0 (clip or apply a softmax/sigmoid first)"
            )
        if not heat.any():
            raise EmptyHeatmapError(
                f"heatmap of shape {heat.shape} is all zero, so it marks no interaction "
                "region; check the model output (or pass heatmap=None)"
            )
        heat.setflags(write=False)
        return heat

    # --- derived -----------------------------------------------------------------------------

    @property
    def points(self) -> np.ndarray:
        """The 32 interaction points (32, 3) [m], interaction frame: 0 (the start), then J."""
        return np.vstack([np.zeros((1, 3)), self.trajectory])

    def heatmap_to_image(self, uv: Any) -> np.ndarray:
        """Map heatmap pixel coordinates (u = column, v = row; pixel centres at integers) to
        full-image pixel coordinates (same convention). ``uv`` is (2,) or (N, 2)."""
        if self.heatmap is None:
            raise InvalidPredictionError("this prediction has no heatmap to map from")
        pts = np.asarray(uv, dtype=float)
        if pts.shape[-1:] != (2,):
            raise InvalidPredictionError(f"uv must be (2,) or (N, 2), got shape {pts.shape}")
        h, w = self.heatmap.shape
        if self.crop_box is not None:
            x1, y1, x2, y2 = self.crop_box
        elif self.image_size is not None:
            x1, y1, x2, y2 = 0.0, 0.0, float(self.image_size[0]), float(self.image_size[1])
        else:
            x1, y1, x2, y2 = 0.0, 0.0, float(w), float(h)
        scale = np.array([(x2 - x1) / w, (y2 - y1) / h])
        return np.array([x1, y1]) + (pts + 0.5) * scale - 0.5

    # --- comparison --------------------------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Prediction):
            return NotImplemented
        same_heat = (self.heatmap is None and other.heatmap is None) or (
            self.heatmap is not None
            and other.heatmap is not None
            and np.array_equal(self.heatmap, other.heatmap)
        )
        return (
            np.array_equal(self.trajectory, other.trajectory)
            and same_heat
            and self.command == other.command
            and self.crop_box == other.crop_box
            and self.image_size == other.image_size
            and self.source == other.source
        )

    __hash__ = None  # type: ignore[assignment]

    # --- JSON --------------------------------------------------------------------------------

    def to_json(self) -> dict[str, Any]:
        """The ``irmt.prediction/1`` dict (floats written exactly; see the module docstring)."""
        return {
            "schema": PREDICTION_SCHEMA,
            "command": self.command.to_json(),
            "trajectory": self.trajectory.tolist(),
            "heatmap": None if self.heatmap is None else self.heatmap.tolist(),
            "crop_box": None if self.crop_box is None else list(self.crop_box),
            "image_size": None if self.image_size is None else list(self.image_size),
            "source": self.source,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any], *, origin: str = "prediction") -> Prediction:
        """Read an ``irmt.prediction/1`` dict; ``origin`` names it in error messages."""
        if not isinstance(data, Mapping):
            raise PredictionFileError(f"{origin}: a prediction is a JSON object, got {type(data)}")
        schema = data.get("schema")
        if schema != PREDICTION_SCHEMA:
            raise PredictionFileError(
                f"{origin}: schema is {schema!r}, this version of irmt reads "
                f"{PREDICTION_SCHEMA!r}; convert the file or use a matching irmt"
            )
        missing = [k for k in ("command", "trajectory") if k not in data]
        if missing:
            raise PredictionFileError(f"{origin}: missing key(s) {missing}")
        err = InvalidPredictionError
        try:
            cmd = data["command"]
            if not isinstance(cmd, Mapping):
                raise PredictionFileError(
                    f"command: expected an object with action, object and motion, got"
                    f" {type(cmd).__name__}"
                )
            for key in ("action", "object", "motion"):
                if key in cmd and (not isinstance(cmd[key], str) or len(cmd[key]) > _TEXT_LIMIT):
                    raise PredictionFileError(
                        f"command.{key}: expected a word of the vocabulary (text), got"
                        f" {type(cmd[key]).__name__}"
                    )
            trajectory = _checked_list(data["trajectory"], "trajectory", 2, (TRAJECTORY_POINTS, 3))
            heatmap = data.get("heatmap")
            if heatmap is not None:
                heatmap = _checked_list(heatmap, "heatmap", 2, None, max_heatmap_pixels())
            crop = data.get("crop_box")
            if crop is not None:
                crop = tuple(_checked_list(crop, "crop_box", 1, (4,)).tolist())
            image_size = data.get("image_size")
            if image_size is not None:
                jsonfile.shape_of(image_size, "image_size", err, 1)
                if len(image_size) != 2:
                    raise err(f"image_size: expected [width, height] [px], got {image_size!r}")
                image_size = tuple(
                    jsonfile.integer(v, f"image_size[{i}]", err, low=1)
                    for i, v in enumerate(image_size)
                )
            source = data.get("source", "unknown")
            if not isinstance(source, str):
                raise err(f"source: expected text, got {type(source).__name__}")
            return cls(
                trajectory=trajectory,
                command=Command.from_json(cmd),
                heatmap=heatmap,
                crop_box=crop,
                image_size=image_size,
                source=source,
            )
        except EmptyHeatmapError as exc:
            raise EmptyHeatmapError(f"{origin}: {exc}") from exc
        except InvalidPredictionError as exc:
            raise InvalidPredictionError(f"{origin}: {exc}") from exc
        except PredictionError as exc:
            raise PredictionFileError(f"{origin}: {exc}") from exc

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the JSON form to ``path`` atomically (temp file + ``os.replace``)."""
        text = json.dumps(self.to_json(), allow_nan=False)
        return atomic_write_text(path, text)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Prediction:
        """Read a file written by :meth:`save` (or any ``irmt.prediction/1`` JSON)."""
        data = jsonfile.read_json(path, what="prediction file", error=PredictionFileError)
        return cls.from_json(data, origin=str(path))
