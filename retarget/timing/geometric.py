"""The geometric path that TOPP-RA times: the joint path's points, merged, parameterized by
joint-space chord length s [rad], and the spline through them (a C² cubic, or a
shape-preserving PCHIP where the cubic would overshoot a position limit)."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np

from retarget.errors import InvalidTimingOptionError
from retarget.timing.coordinates import coordinate_map, joint_layout
from retarget.timing.options import TimingOptions
from retarget.timing.spline import CubicSplinePath
from robots import Robot

__all__ = ["GeometricPath", "PchipPath", "cubic_piece_range", "geometric_path"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class GeometricPath:
    """The joint-space curve a trajectory follows (what TOPP-RA times), before timing.

    ``s`` (M,) [rad]: the joint-space chord length at the kept (merged) points ``X`` (M, nv,
    one coordinate per velocity coordinate); ``row_s`` (N,) the path parameter of every input
    row (a merged row takes its kept neighbour's); ``kind`` "cubic" (a C² cubic spline through
    the points) or "pchip" (shape-preserving, used when the cubic would overshoot a position
    limit between points); ``spline(s, order)`` evaluates positions (order 0) or their first
    and second derivatives in s."""

    s: np.ndarray
    X: np.ndarray
    row_s: np.ndarray
    kind: str
    spline: Any

    def __call__(self, s: np.ndarray, order: int = 0) -> np.ndarray:
        return self.spline(s, order)


def geometric_path(robot: Robot, path, options: TimingOptions | None = None) -> GeometricPath:
    """The curve :func:`retarget.timing.toppra.time_parameterize` would time for ``path``
    (JointPath or (N, nq) array): merged points, chord-length parameter and the spline
    through them. A path of a single distinct point has ``s == [0]`` and no spline
    (``spline`` None)."""
    o = options if options is not None else TimingOptions()
    coords = coordinate_map(joint_layout(robot.model))
    Q = _path_input(robot, path)
    X, of = _merge(coords.angles(Q), o.merge_tolerance)
    if len(X) < 2:
        return GeometricPath(np.zeros(1), X, np.zeros(len(Q)), "point", None)
    d = np.diff(X, axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.sqrt(np.einsum("ij,ij->i", d, d)))])
    spline = CubicSplinePath(s, X)  # toppra.SplineInterpolator(s, X), without scipy
    kind = "cubic"
    lo, hi = robot.angle_limits()
    finite = np.isfinite(lo)
    if finite.any():
        p_lo, p_hi = _cubic_range(spline.cspl)
        span = (hi - lo)[finite]
        over = np.maximum(lo[finite] - p_lo[finite], p_hi[finite] - hi[finite]) / span
        if over.max() > o.tolerance:
            log.debug("cubic path overshoots a position limit by %.3g; using PCHIP", over.max())
            spline = PchipPath(s, X)
            kind = "pchip"
    return GeometricPath(s, X, s[of], kind, spline)


def _path_input(robot: Robot, path) -> np.ndarray:
    """The (N, nq) configurations of ``path`` (a JointPath's reached prefix), checked."""
    Q = path.reached_dense() if hasattr(path, "reached_dense") else path
    try:
        Q = np.array(Q, float)
    except (TypeError, ValueError) as exc:
        raise InvalidTimingOptionError(
            f"the joint path must be a JointPath or an (N, nq) array, got {type(path).__name__}"
        ) from exc
    nq = robot.model.nq
    if Q.ndim != 2 or Q.shape[1] != nq or Q.shape[0] < 1:
        raise InvalidTimingOptionError(
            f"the joint path must be (N >= 1, {nq}) configurations of {robot.name}, got"
            f" shape {Q.shape}"
        )
    if not np.isfinite(Q).all():
        row = int(np.flatnonzero(~np.isfinite(Q).all(axis=1))[0])
        raise InvalidTimingOptionError(f"joint path row {row} is not finite: {Q[row].tolist()}")
    return Q


def _merge(X: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Drop rows closer than ``tol`` (max norm) to the previous kept row; the last row is kept
    (replacing a kept row within ``tol`` of it). Returns the kept rows and, per input row,
    the index of the kept row that stands for it."""
    keep = [0]
    for i in range(1, len(X)):
        if np.abs(X[i] - X[keep[-1]]).max() >= tol:
            keep.append(i)
    last = len(X) - 1
    if keep[-1] != last:
        if len(keep) > 1:
            keep[-1] = last  # the end point is exact; the one it replaces was within tol
        elif np.abs(X[last] - X[0]).max() > 0.0:
            keep.append(last)  # a path shorter than tol still ends where it should
    kept = np.asarray(keep, int)
    of = np.clip(np.searchsorted(kept, np.arange(len(X)), side="right") - 1, 0, len(kept) - 1)
    return X[kept], of


class PchipPath:
    """A toppra geometric path through the points by shape-preserving PCHIP (no overshoot).

    ``ppoly`` is the scipy ``PchipInterpolator`` (a cubic PPoly) of the positions."""

    def __init__(self, s: np.ndarray, X: np.ndarray):
        # Deferred: scipy.interpolate costs 0.25 s of start-up and most paths never need PCHIP.
        from scipy.interpolate import PchipInterpolator

        self.ppoly = PchipInterpolator(s, X, axis=0)
        self._d = self.ppoly.derivative()
        self._dd = self._d.derivative()
        self._s = s
        self._X = X

    def __call__(self, path_positions, order: int = 0):
        return (self.ppoly, self._d, self._dd)[order](path_positions)

    @property
    def dof(self) -> int:
        return self._X.shape[1]

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([self._s[0], self._s[-1]])

    @property
    def waypoints(self):
        return self._s, self._X

    def eval(self, s):
        return self(s, 0)

    def evald(self, s):
        return self(s, 1)

    def evaldd(self, s):
        return self(s, 2)


def _cubic_range(pp) -> tuple[np.ndarray, np.ndarray]:
    """Exact per-column (min, max), each (n,), of a scipy cubic PPoly (coefficients
    (4, m, n)): the piece ends and the real roots of the derivative inside each piece."""
    lo, hi = cubic_piece_range(pp)
    return lo.min(axis=0), hi.max(axis=0)


def cubic_piece_range(pp) -> tuple[np.ndarray, np.ndarray]:
    """Exact (min, max), each (m, n), of every piece and column of a scipy cubic PPoly
    (coefficients (4, m, n)): the piece ends and the real roots of the derivative inside."""
    c = pp.c  # c[0] τ³ + c[1] τ² + c[2] τ + c[3] on [x_i, x_i+1]
    h = np.diff(pp.x)[:, None]
    a3, a2, a1, a0 = c[0], c[1], c[2], c[3]
    p1 = ((a3 * h + a2) * h + a1) * h + a0
    lo = np.minimum(a0, p1)
    hi = np.maximum(a0, p1)
    A, B, C = 3 * a3, 2 * a2, a1
    disc = B * B - 4 * A * C
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.maximum(disc, 0.0))
        roots = ((-B + sq) / (2 * A), (-B - sq) / (2 * A), np.where(B != 0, -C / B, -1.0))
    for r in roots:
        ok = (disc >= 0) & (r > 0) & (r < h) & np.isfinite(r)
        r = np.where(ok, r, 0.0)
        pr = ((a3 * r + a2) * r + a1) * r + a0
        lo = np.minimum(lo, np.where(ok, pr, np.inf))
        hi = np.maximum(hi, np.where(ok, pr, -np.inf))
    return lo, hi
