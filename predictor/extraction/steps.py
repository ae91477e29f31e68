"""The steps of Section IV.B, each its own function (torch-free, numpy only).

In order, as :func:`predictor.extraction.extract_trajectory` chains them:

1. :func:`box_centres` — the centre pixel of each frame's hand box.
2. :func:`centre_depths` — the depth at each centre: the median of the valid values in a window
   (:func:`predictor.camera.depth.depth_in_window`).
3. :func:`remove_blind_area` — drop centres in the camera's blind area: no valid depth in the
   window (zero, NaN, or outside the depth range).
4. :func:`remove_depth_jumps` — drop a centre whose depth changed by more than 10 % from the
   previous kept one.
5. :func:`moving_average` — a moving-average filter of width 5 over the kept (u, v, depth).
6. :func:`deproject_centres` — pixel + depth → points in the camera frame.
7. :func:`to_robot_frame` — camera frame → robot base frame.
8. :func:`resample` — to 31 points, uniform in time between the first and last kept frame.
9. :func:`subtract_first` — relative to the first point; then :func:`to_interaction_frame`
   turns it about the vertical by the start point's bearing from the base (the interaction
   frame of ``docs/contributing.md``: x horizontal from the base towards the object, z up).

A *keep mask* is a ``(T,)`` bool array over the recording's frames; each removal step takes one
and returns a new one (it never widens it).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from predictor.camera.intrinsics import (
    DEFAULT_DEPTH_RANGE,
    DEFAULT_DEPTH_WINDOW,
    Intrinsics,
    depth_in_window,
)
from predictor.camera.pose import as_pose_matrix
from predictor.errors import ExtractionError, NoValidCentresError

__all__ = [
    "box_centres",
    "centre_depths",
    "deproject_centres",
    "moving_average",
    "remove_blind_area",
    "remove_depth_jumps",
    "resample",
    "subtract_first",
    "to_interaction_frame",
    "to_robot_frame",
]


def box_centres(boxes: Any) -> np.ndarray:
    """Centres ``(T, 2)`` ``(u, v)`` [px, pixel-centre convention] of ``(T, 4)`` boxes
    ``(x1, y1, x2, y2)`` [px, edge coordinates]; NaN rows (frames without a box) stay NaN."""
    b = np.asarray(boxes, dtype=float)
    if b.ndim != 2 or b.shape[1] != 4:
        raise ExtractionError(f"box_centres expects (T, 4) boxes, got shape {b.shape}")
    return np.column_stack([(b[:, 0] + b[:, 2]) / 2.0 - 0.5, (b[:, 1] + b[:, 3]) / 2.0 - 0.5])


def centre_depths(
    depth: Callable[[int], np.ndarray] | Any,
    centres: Any,
    *,
    window: int = DEFAULT_DEPTH_WINDOW,
    depth_scale: float | None = None,
    depth_range: tuple[float, float] = DEFAULT_DEPTH_RANGE,
) -> np.ndarray:
    """Depth [m] at each centre: the median of the valid values in a ``window`` × ``window``
    window; NaN where the centre is NaN, outside the image, or has no valid value.

    Args:
        depth: ``(T, H, W)`` raw depth frames, or a function ``frame -> (H, W)``.
        centres: ``(T, 2)`` pixels (NaN rows = no centre).
        window, depth_scale, depth_range: see :func:`predictor.camera.depth.depth_in_window`.
    """
    c = np.asarray(centres, dtype=float)
    if callable(depth):
        frame = depth
    else:
        frames = np.asarray(depth)

        def frame(i: int) -> np.ndarray:
            return frames[i]

    out = np.full(len(c), np.nan)
    for i, (u, v) in enumerate(c):
        if not (math.isfinite(u) and math.isfinite(v)):
            continue
        img = frame(i)
        h, w = img.shape
        if not (0 <= round(u) < w and 0 <= round(v) < h):
            continue
        out[i] = depth_in_window(
            img, (u, v), window=window, depth_scale=depth_scale, depth_range=depth_range
        )
    return out


def remove_blind_area(
    depths: Any,
    keep: Any | None = None,
    depth_range: tuple[float, float] = DEFAULT_DEPTH_RANGE,
) -> np.ndarray:
    """Keep mask without the centres in the camera's blind area: depth NaN (no valid value in
    the window, or no centre) or outside ``depth_range`` [m]."""
    d = np.asarray(depths, dtype=float)
    k = np.ones(len(d), bool) if keep is None else np.array(keep, bool)
    lo, hi = depth_range
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(d) & (d >= lo) & (d <= hi)
    return k & valid


def remove_depth_jumps(
    depths: Any,
    keep: Any,
    max_change: float = 0.10,
    *,
    anchor: str = "median",
    anchor_window: int = 5,
) -> np.ndarray:
    """Keep mask without the centres whose depth differs from the previous *kept* one's by more
    than ``max_change`` (relative: ``|d_t − d_prev| > max_change · d_prev``).

    The first kept centre is the reference for the second. With ``anchor="first"`` (the paper
    taken literally) it is the first valid centre, so a spike there would remove every
    following centre; with ``anchor="median"`` (default) it is the first valid centre within
    ``max_change`` of the median of the first ``anchor_window`` valid depths (earlier ones go).
    """
    d = np.asarray(depths, dtype=float)
    k = np.array(keep, bool)
    if not (max_change > 0):
        raise ExtractionError(f"max_depth_change={max_change!r} must be > 0 (the paper: 0.10)")
    if anchor not in ("median", "first"):
        raise ExtractionError(f"anchor={anchor!r}: use 'median' or 'first'")
    idx = np.flatnonzero(k)
    out = np.zeros_like(k)
    if idx.size == 0:
        return out
    start = 0
    if anchor == "median":
        ref = float(np.median(d[idx[:anchor_window]]))
        close = np.flatnonzero(np.abs(d[idx] - ref) <= max_change * (1.0 + 1e-9) * ref)
        start = int(close[0]) if close.size else 0
    prev = d[idx[start]]
    out[idx[start]] = True
    bound = max_change * (1.0 + 1e-9)  # exactly max_change stays, whatever the rounding
    for i in idx[start + 1 :]:
        if abs(d[i] - prev) <= bound * prev:
            out[i] = True
            prev = d[i]
    return out


def moving_average(values: Any, width: int = 5, *, edges: str = "truncate") -> np.ndarray:
    """Centred moving average of width ``width`` (odd) along the first axis of ``(K, ...)``.

    ``edges`` says what happens within ``width // 2`` points of either end:

    - ``"truncate"`` (default, like MATLAB's ``movmean`` or pandas'
      ``rolling(center=True, min_periods=1)``): the window is cut at the end, so the first point
      averages the first ``width // 2 + 1`` points;
    - ``"shrink"`` (MATLAB's ``smooth``): the window shrinks symmetrically, the end points stay
      unfiltered and a uniform straight motion is reproduced exactly;
    - ``"valid"``: only the ``K − width + 1`` full windows (the result is shorter).

    The result has the input's length except for ``"valid"``; ``width = 1`` is the identity.
    Fewer than ``width`` points raise :class:`~predictor.errors.NoValidCentresError`.
    """
    x = np.asarray(values, dtype=float)
    if isinstance(width, bool) or int(width) != width or width < 1 or width % 2 == 0:
        raise ExtractionError(f"filter width={width!r} must be a positive odd integer (paper: 5)")
    if edges not in ("truncate", "shrink", "valid"):
        raise ExtractionError(f"edges={edges!r}: use 'truncate', 'shrink' or 'valid'")
    width = int(width)
    if len(x) < width:
        raise NoValidCentresError(
            f"only {len(x)} centres are left for the moving-average filter of width {width}; the "
            "recording has too few frames with a hand box and valid depth (check the boxes, the "
            "depth scale and the depth range, or relax max_depth_change)"
        )
    half = width // 2
    n = len(x)
    csum = np.concatenate([np.zeros((1, *x.shape[1:])), np.cumsum(x, axis=0)])
    if edges == "valid":
        return (csum[width:] - csum[: n - width + 1]) / width
    out = np.empty_like(x)
    for i in range(n):
        if edges == "shrink":
            r = min(half, i, n - 1 - i)
            lo, hi = i - r, i + r + 1
        else:
            lo, hi = max(0, i - half), min(n, i + half + 1)
        out[i] = (csum[hi] - csum[lo]) / (hi - lo)
    return out


def deproject_centres(intrinsics: Intrinsics, pixels: Any, depths: Any) -> np.ndarray:
    """Points ``(K, 3)`` [m] in the camera frame (x right, y down, z forward) of ``(K, 2)``
    pixels at depths ``(K,)`` [m] (the z coordinate)."""
    return intrinsics.deproject(np.asarray(pixels, dtype=float).reshape(-1, 2), np.asarray(depths))


def to_robot_frame(points: Any, camera_pose: Any) -> np.ndarray:
    """Points ``(K, 3)`` from the camera frame into the robot base frame, with ``camera_pose``
    the camera in the base frame (``pinocchio.SE3`` or 4×4): ``p_base = R p_cam + t``."""
    m = as_pose_matrix(camera_pose)
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    return p @ m[:3, :3].T + m[:3, 3]


def resample(points: Any, times: Any, n: int = 31) -> np.ndarray:
    """``n`` points, linearly interpolated at ``n`` times uniform between the first and the last
    of ``times`` (``(K,)`` increasing: the kept frames' times, so removed frames are bridged)."""
    p = np.asarray(points, dtype=float)
    t = np.asarray(times, dtype=float)
    if isinstance(n, bool) or int(n) != n or n < 2:
        raise ExtractionError(f"points={n!r} must be an integer >= 2 (the paper: 31)")
    if len(p) < 2 or len(t) != len(p):
        raise NoValidCentresError(
            f"resampling needs at least 2 kept centres with one time each, got {len(p)} centres "
            f"and {len(t)} times"
        )
    if np.any(np.diff(t) <= 0):
        raise ExtractionError("resample: the kept frames' times must increase")
    grid = np.linspace(t[0], t[-1], int(n))
    return np.column_stack([np.interp(grid, t, p[:, j]) for j in range(p.shape[1])])


def subtract_first(points: Any) -> np.ndarray:
    """``points − points[0]``: the trajectory relative to its first point (a new array)."""
    p = np.asarray(points, dtype=float)
    return p - p[0]


def to_interaction_frame(relative: Any, start: Any) -> np.ndarray:
    """Turn a base-frame trajectory relative to its start about the vertical (z) by minus the
    start point's bearing ``atan2(y, x)`` from the base, so that x points horizontally from the
    base towards the start: the interaction frame (z up, y = z × x)."""
    s = np.asarray(start, dtype=float).reshape(3)
    if math.hypot(s[0], s[1]) < 1e-6:
        raise ExtractionError(
            f"the start point {s.tolist()} is above the base origin: its bearing, hence the "
            "interaction frame's x axis, is undefined"
        )
    b = math.atan2(s[1], s[0])
    c, si = math.cos(b), math.sin(b)
    rot_inv = np.array([[c, si, 0.0], [-si, c, 0.0], [0.0, 0.0, 1.0]])  # R_z(-bearing)
    return np.asarray(relative, dtype=float) @ rot_inv.T
