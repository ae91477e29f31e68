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

from predictor.atomic import atomic_write_text
from predictor.command import Command
from predictor.errors import (
    EmptyHeatmapError,
    InvalidPredictionError,
    PredictionError,
    PredictionFileError,
)

__all__ = ["PREDICTION_SCHEMA", "TRAJECTORY_POINTS", "Prediction"]

PREDICTION_SCHEMA = "irmt.prediction/1"
TRAJECTORY_POINTS = 31
START_TOLERANCE = 1e-3  # [m] how far J[0] may be from 0


def _array(value: Any, what: str) -> np.ndarray:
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
        offset = float(np.linalg.norm(traj[0]))
        if offset > START_TOLERANCE:
            raise InvalidPredictionError(
                f"trajectory[0] = {traj[0].tolist()} is {offset * 1000:.1f} mm from 0 (more than "
                "1 mm); subtract the first point: trajectory - trajectory[0]"
            )
        traj.setflags(write=False)
        object.__setattr__(self, "trajectory", traj)

        if not isinstance(self.command, Command):
            raise InvalidPredictionError(
                f"command must be a Command, got {self.command!r}; use Command.parse(text)"
            )
        if self.heatmap is not None:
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
            object.__setattr__(self, "heatmap", heat)
        if self.crop_box is not None:
            if self.heatmap is None:
                raise InvalidPredictionError("crop_box given without a heatmap; drop one or both")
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
        image_size = data.get("image_size")
        try:
            return cls(
                trajectory=data["trajectory"],
                command=Command.from_json(data["command"]),
                heatmap=data.get("heatmap"),
                crop_box=None if data.get("crop_box") is None else tuple(data["crop_box"]),
                image_size=None if image_size is None else tuple(image_size),
                source=data.get("source", "unknown"),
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
        file = Path(path)
        try:
            text = file.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise PredictionFileError(f"{file}: cannot read the prediction file: {exc}") from exc
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise PredictionFileError(
                f"{file}: not valid JSON ({exc}); a prediction file is written by "
                "Prediction.save (schema irmt.prediction/1)"
            ) from exc
        return cls.from_json(data, origin=str(file))
