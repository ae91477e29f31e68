"""Interaction-region centre and the square object crop of Section VI.E (torch-free).

Pixel conventions are those of :mod:`predictor.camera`: ``(u, v)`` = (column, row) [px], integer
values at pixel centres. A heatmap ``R`` is ``(H, W)`` with ``R[v, u]`` at heatmap pixel
``(u, v)``.

The start point of an interaction (Section VI.E): "the minimum enclosing bounding box [of the
interaction region] is computed first, then the center of the bounding box is used as the
starting point". The region is the set of heatmap pixels whose value is at least
``threshold × max(R)`` (``threshold = 0.5`` by default: the half-maximum contour, our choice, the
paper gives no value); :func:`region_centre` returns the centre of their bounding box.
``method="peak"`` returns the arg-max instead.

The object crop (Section VI.E): "we crop a square area with the long edge of the bounding box as
the length of the square's edge". :func:`square_crop` centres that square on the detection box and
keeps its full size at the image borders: the part outside the image is **padded** (with zeros by
:func:`crop_image`), not clipped and not shifted, so the object stays centred and the map from
crop pixels to image pixels is one scale and one offset (:class:`CropBox`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from predictor.errors import EmptyHeatmapError, InvalidBoxError

__all__ = [
    "DEFAULT_REGION_THRESHOLD",
    "CropBox",
    "box_centre",
    "crop_image",
    "region_box",
    "region_centre",
    "square_crop",
]

DEFAULT_REGION_THRESHOLD = 0.5
"""Heatmap values at least this fraction of the maximum belong to the interaction region."""


def _heatmap(heatmap: Any) -> np.ndarray:
    r = np.asarray(heatmap, dtype=float)
    if r.ndim != 2 or r.shape[0] < 1 or r.shape[1] < 1:
        raise EmptyHeatmapError(f"A heatmap must be a non-empty (H, W) array, got {r.shape}.")
    if not np.isfinite(r).all():
        raise EmptyHeatmapError(
            f"The {r.shape[0]}×{r.shape[1]} heatmap holds NaN or infinite values; a heatmap is "
            "finite and non-negative."
        )
    if not r.max() > 0.0:
        raise EmptyHeatmapError(
            f"The {r.shape[0]}×{r.shape[1]} heatmap has no positive value (max {r.max()!r}), so "
            "it marks no interaction region; check the prediction (a model that outputs logits "
            "needs a softmax or sigmoid first)."
        )
    return r


def region_box(heatmap: Any, threshold: float = DEFAULT_REGION_THRESHOLD) -> np.ndarray:
    """The minimum box ``(u_min, v_min, u_max, v_max)`` [heatmap px, inclusive pixel centres]
    enclosing the pixels whose value is at least ``threshold × max``.

    ``threshold`` is relative to the maximum, in (0, 1]. Raises
    :class:`~predictor.errors.EmptyHeatmapError` for an all-zero or non-finite heatmap.
    """
    if not (isinstance(threshold, (int, float)) and 0.0 < threshold <= 1.0):
        raise EmptyHeatmapError(
            f"Region threshold={threshold!r} must be in (0, 1] (a fraction of the heatmap's max)."
        )
    r = _heatmap(heatmap)
    rows, cols = np.nonzero(r >= threshold * r.max())
    return np.array([cols.min(), rows.min(), cols.max(), rows.max()], dtype=float)


def region_centre(
    heatmap: Any,
    *,
    method: str = "box",
    threshold: float = DEFAULT_REGION_THRESHOLD,
) -> np.ndarray:
    """The centre ``(u, v)`` [heatmap px] of the interaction region.

    Args:
        heatmap: ``(H, W)`` non-negative map (any scale).
        method: ``"box"`` (the paper): the centre of :func:`region_box`; ``"peak"``: the pixel of
            the maximum (the first one in row-major order on ties).
        threshold: the fraction of the maximum that delimits the region (``"box"`` only).
    """
    if method == "box":
        u0, v0, u1, v1 = region_box(heatmap, threshold)
        return np.array([(u0 + u1) / 2.0, (v0 + v1) / 2.0])
    if method == "peak":
        r = _heatmap(heatmap)
        v, u = np.unravel_index(int(np.argmax(r)), r.shape)
        return np.array([float(u), float(v)])
    raise EmptyHeatmapError(f"Unknown region method {method!r}; use 'box' (the paper) or 'peak'.")


@dataclass(frozen=True)
class CropBox:
    """A rectangle of a full image that was cut out (and maybe resized), in full-image pixels.

    ``x0, y0`` is the crop's top-left corner in continuous coordinates whose origin is the
    top-left *corner* of image pixel ``(0, 0)``: the crop covers ``[x0, x0 + width) × [y0, y0 +
    height)``, i.e. image pixels ``x0 … x0 + width − 1`` when the values are whole (what
    :func:`square_crop` returns; the crop may reach outside the image, where :func:`crop_image`
    pads). This is the ``crop_box = (x1, y1, x2, y2) = (x0, y0, x0 + width, y0 + height)`` of
    :class:`predictor.prediction.Prediction`. A map computed on the crop resized to ``(H, W)`` (a
    heatmap; ``H``, ``W`` may be smaller than the crop) maps back with the pixel-area convention of
    ``cv2.resize`` / ``torch.nn.functional.interpolate(align_corners=False)``:
    ``u = x0 + (u_h + 0.5) · width / W − 0.5`` (pixel centres at integers on both sides).
    """

    x0: float
    y0: float
    width: float
    height: float

    def __post_init__(self) -> None:
        for name in ("x0", "y0", "width", "height"):
            value = getattr(self, name)
            try:
                number = float(value)
            except (TypeError, ValueError) as exc:
                raise InvalidBoxError(f"CropBox {name}={value!r} is not a number [px].") from exc
            if isinstance(value, bool) or not math.isfinite(number):
                raise InvalidBoxError(f"CropBox {name}={value!r} must be a finite number [px].")
            object.__setattr__(self, name, number)
        if not (self.width > 0 and self.height > 0):
            raise InvalidBoxError(
                f"CropBox of size {self.width}×{self.height} px is empty; both sides must be > 0."
            )

    @classmethod
    def full(cls, width: int, height: int) -> CropBox:
        """The whole ``width`` × ``height`` image (the heatmap covers the full image)."""
        return cls(0, 0, width, height)

    @property
    def xyxy(self) -> tuple[float, float, float, float]:
        """``(x0, y0, x1, y1)`` with ``x1 = x0 + width`` (exclusive), in full-image pixels."""
        return (self.x0, self.y0, self.x0 + self.width, self.y0 + self.height)

    def to_image(self, points: Any, map_shape: tuple[int, int] | None = None) -> np.ndarray:
        """Full-image pixels of points ``(2,)`` or ``(N, 2)`` given on the crop.

        Args:
            points: ``(u, v)`` [px] on the crop resized to ``map_shape = (H, W)`` (e.g. heatmap
                pixels), or on the crop at its own size when ``map_shape`` is ``None``.
        """
        p = _points(points)
        sx, sy = self._scale(map_shape)
        out = np.empty_like(p)
        out[..., 0] = self.x0 + (p[..., 0] + 0.5) * sx - 0.5
        out[..., 1] = self.y0 + (p[..., 1] + 0.5) * sy - 0.5
        return out

    def to_map(self, points: Any, map_shape: tuple[int, int] | None = None) -> np.ndarray:
        """The inverse of :meth:`to_image`: full-image pixels to crop (or map) pixels."""
        p = _points(points)
        sx, sy = self._scale(map_shape)
        out = np.empty_like(p)
        out[..., 0] = (p[..., 0] - self.x0 + 0.5) / sx - 0.5
        out[..., 1] = (p[..., 1] - self.y0 + 0.5) / sy - 0.5
        return out

    def _scale(self, map_shape: tuple[int, int] | None) -> tuple[float, float]:
        if map_shape is None:
            return 1.0, 1.0
        if len(map_shape) != 2 or min(map_shape) < 1:
            raise InvalidBoxError(f"map_shape={map_shape!r} must be (H, W) with H, W >= 1.")
        return self.width / map_shape[1], self.height / map_shape[0]

    def to_json(self) -> dict[str, float]:
        """``{"x0", "y0", "width", "height"}`` [full-image px]."""
        return {"x0": self.x0, "y0": self.y0, "width": self.width, "height": self.height}

    @classmethod
    def from_json(cls, data: Any) -> CropBox:
        """From :meth:`to_json`'s dict, or a 4-sequence ``(x0, y0, x1, y1)`` (exclusive end)."""
        if isinstance(data, dict):
            try:
                return cls(data["x0"], data["y0"], data["width"], data["height"])
            except KeyError as exc:
                raise InvalidBoxError(
                    f"CropBox JSON lacks {exc.args[0]!r}; it needs x0, y0, width, height."
                ) from exc
        if isinstance(data, Sequence) and len(data) == 4:
            x0, y0, x1, y1 = data
            return cls(x0, y0, x1 - x0, y1 - y0)
        raise InvalidBoxError(
            f"Cannot read a crop box from {data!r}; give {{x0, y0, width, height}} or "
            "(x0, y0, x1, y1)."
        )


def _points(points: Any) -> np.ndarray:
    p = np.array(points, dtype=float)
    if p.shape[-1:] != (2,) or p.ndim > 2 or not np.isfinite(p).all():
        raise InvalidBoxError(
            f"Expected finite (u, v) points of shape (2,) or (N, 2), got {p.shape}."
        )
    return p


def box_centre(box: Any) -> np.ndarray:
    """The centre ``(u, v)`` [px, pixel-centre convention] of a box ``(x1, y1, x2, y2)`` given in
    edge coordinates (the top-left corner of pixel ``(0, 0)`` is ``(0, 0)``): a box covering
    pixels 10…19 is ``x1 = 10, x2 = 20`` and its centre is ``u = 14.5``."""
    b = _box(box)
    return np.array([(b[0] + b[2]) / 2.0 - 0.5, (b[1] + b[3]) / 2.0 - 0.5])


def _box(box: Any) -> np.ndarray:
    b = np.asarray(box, dtype=float).reshape(-1)
    if b.shape != (4,) or not np.isfinite(b).all():
        raise InvalidBoxError(f"A box is four finite numbers (x1, y1, x2, y2) [px], got {box!r}.")
    if not (b[2] > b[0] and b[3] > b[1]):
        raise InvalidBoxError(
            f"Box {b.tolist()} is empty or inverted; it is (x1, y1, x2, y2) with x2 > x1 and "
            "y2 > y1."
        )
    return b


def square_crop(box: Any, image_size: tuple[int, int] | None = None) -> CropBox:
    """The square crop of Section VI.E around a detection box.

    Args:
        box: ``(x1, y1, x2, y2)`` [px] of the detection in edge coordinates (the top-left corner
            of pixel ``(0, 0)`` is ``(0, 0)``, as detectors and
            :class:`~predictor.prediction.Prediction`'s ``crop_box`` write them).
        image_size: ``(width, height)`` of the image, only to reject a box entirely outside it.

    Returns:
        A square :class:`CropBox` with whole-pixel corners whose side is the long edge of the box
        (rounded, at least 1) and whose centre is the box's (to half a pixel). It is not clipped:
        at the image border the crop is padded (:func:`crop_image`).
    """
    x1, y1, x2, y2 = _box(box)
    if image_size is not None:
        w, h = image_size
        if x2 <= 0 or y2 <= 0 or x1 >= w or y1 >= h:
            raise InvalidBoxError(
                f"Detection box {[float(v) for v in (x1, y1, x2, y2)]} lies outside the"
                f" {w}×{h} image."
            )
    side = max(1, round(max(x2 - x1, y2 - y1)))
    x0 = math.floor((x1 + x2) / 2.0 - side / 2.0 + 0.5)
    y0 = math.floor((y1 + y2) / 2.0 - side / 2.0 + 0.5)
    return CropBox(x0, y0, side, side)


def crop_image(image: Any, crop: CropBox, fill: float = 0) -> np.ndarray:
    """Cut ``crop`` out of ``image`` (``(H, W)`` or ``(H, W, C)``), padding outside with ``fill``.

    The crop's corners are rounded to whole pixels first (:func:`square_crop`'s already are).
    Returns a new array of shape ``(height, width[, C])`` and the image's dtype.
    """
    img = np.asarray(image)
    if img.ndim not in (2, 3):
        raise InvalidBoxError(f"crop_image expects an (H, W) or (H, W, C) image, got {img.shape}.")
    h, w = img.shape[:2]
    x0, y0, x1, y1 = (round(v) for v in crop.xyxy)
    if x1 <= x0 or y1 <= y0:
        raise InvalidBoxError(f"Crop {crop.to_json()} is less than one pixel wide or high.")
    if max(x1 - x0, y1 - y0) > 2 * max(h, w, 1):  # the padding alone could fill the memory
        raise InvalidBoxError(
            f"Crop {crop.to_json()} is more than twice the {w}×{h} image; give a box in the"
            " image's pixels"
        )
    out = np.full((y1 - y0, x1 - x0, *img.shape[2:]), fill, dtype=img.dtype)
    sx0, sy0, sx1, sy1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    if sx1 > sx0 and sy1 > sy0:
        out[sy0 - y0 : sy1 - y0, sx0 - x0 : sx1 - x0] = img[sy0:sy1, sx0:sx1]
    return out
