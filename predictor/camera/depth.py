"""Robust depth reading: a depth image in metres, the median of the valid depths in a window.

Pixels follow :mod:`predictor.camera`'s convention: ``depth[v, u]`` is the value at ``(u, v)``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from predictor.errors import InvalidPixelError, NoValidDepthError

__all__ = [
    "DEFAULT_DEPTH_RANGE",
    "DEFAULT_DEPTH_WINDOW",
    "depth_in_window",
    "depth_to_metres",
    "robust_depth",
]

DEFAULT_DEPTH_WINDOW = 5
"""Side [px] of the square window whose valid depths are median-filtered (odd)."""

DEFAULT_DEPTH_RANGE = (0.1, 10.0)
"""Valid depth range [m]: outside it a depth is the camera's blind area (RealSense D4xx-like)."""


def depth_to_metres(depth: Any, depth_scale: float | None = None) -> np.ndarray:
    """A depth image as float metres (a new array).

    Args:
        depth: ``(H, W)`` depth image, integer (e.g. ``uint16`` raw units) or float.
        depth_scale: metres per raw unit. ``None`` means 0.001 (millimetres, the RealSense and
            Kinect default) for an integer image and 1.0 (already metres) for a float one.
    """
    arr = np.asarray(depth)
    if depth_scale is None:
        depth_scale = 0.001 if np.issubdtype(arr.dtype, np.integer) else 1.0
    if not (math.isfinite(depth_scale) and depth_scale > 0):
        raise InvalidPixelError(
            f"depth_scale={depth_scale!r} m per unit is not positive; RealSense's is 0.001."
        )
    return arr.astype(float) * float(depth_scale)


def depth_in_window(
    depth: Any,
    pixel: Any,
    *,
    window: int = DEFAULT_DEPTH_WINDOW,
    depth_scale: float | None = None,
    depth_range: tuple[float, float] = DEFAULT_DEPTH_RANGE,
) -> float:
    """The median of the valid depths [m] in a square window centred on ``pixel``, or NaN.

    The window is ``window`` × ``window`` pixels centred on the pixel nearest to ``(u, v)``,
    cut at the image borders. A raw value is valid when it is finite, non-zero and, once scaled,
    inside ``depth_range`` [m] (outside is the camera's blind area). NaN means no valid value;
    :func:`robust_depth` raises instead.
    """
    arr = np.asarray(depth)
    if arr.ndim != 2:
        raise InvalidPixelError(f"A depth image must be (H, W), got shape {arr.shape}.")
    if isinstance(window, bool) or int(window) != window or window < 1 or window % 2 == 0:
        raise InvalidPixelError(f"Depth window={window!r} must be a positive odd number of pixels.")
    lo, hi = float(depth_range[0]), float(depth_range[1])
    if not (0.0 <= lo < hi):
        raise InvalidPixelError(
            f"depth_range={depth_range!r} must be (min, max) [m] with 0 <= min < max."
        )
    uv = np.asarray(pixel, dtype=float).reshape(-1)
    if uv.shape != (2,) or not np.isfinite(uv).all():
        raise InvalidPixelError(f"Expected one pixel (u, v) [px], got {pixel!r}.")
    h, w = arr.shape
    u, v = round(float(uv[0])), round(float(uv[1]))
    if not (0 <= u < w and 0 <= v < h):
        raise InvalidPixelError(
            f"Pixel ({uv[0]:.2f}, {uv[1]:.2f}) is outside the {w}×{h} depth image."
        )
    half = int(window) // 2
    patch = arr[max(v - half, 0) : v + half + 1, max(u - half, 0) : u + half + 1]
    metres = depth_to_metres(patch, depth_scale)
    valid = np.isfinite(metres) & (metres > 0.0) & (metres >= lo) & (metres <= hi)
    if not valid.any():
        return float("nan")
    return float(np.median(metres[valid]))


def robust_depth(
    depth: Any,
    pixel: Any,
    *,
    window: int = DEFAULT_DEPTH_WINDOW,
    depth_scale: float | None = None,
    depth_range: tuple[float, float] = DEFAULT_DEPTH_RANGE,
) -> float:
    """The depth [m] at ``pixel``: the median of the valid values in a window (see
    :func:`depth_in_window`). Raises :class:`~predictor.errors.NoValidDepthError` naming the pixel
    and the window when no value in it is valid."""
    value = depth_in_window(
        depth, pixel, window=window, depth_scale=depth_scale, depth_range=depth_range
    )
    if math.isnan(value):
        uv = np.asarray(pixel, dtype=float).reshape(-1)
        raise NoValidDepthError(
            f"No valid depth in the {window}×{window} window around pixel ({uv[0]:.2f}, "
            f"{uv[1]:.2f}) (valid: non-zero and within {depth_range[0]}–{depth_range[1]} m "
            "after scaling). The point is in the camera's blind area or the depth scale is "
            "wrong; widen the window, check depth_scale, or pick another pixel."
        )
    return value
