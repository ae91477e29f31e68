"""A numpy-only C² cubic spline through points, as toppra's default path (no scipy).

:class:`CubicSplinePath` interpolates the points ``(s_i, X_i)`` (``s`` strictly increasing, the
path parameter; ``X`` (M,) or (M, n), one column per coordinate, in the coordinates' own
units) with the *not-a-knot* end conditions, the ``bc_type`` default of
``toppra.SplineInterpolator`` and of ``scipy.interpolate.CubicSpline``. It is the same spline
as ``toppra.SplineInterpolator(s, X)`` (to rounding, about 1e-15 relative: the same
tridiagonal system for the knot slopes, the same Hermite coefficients, the same piece
lookup), and it speaks toppra's ``AbstractGeometricPath`` protocol (``__call__(s, order)``,
``dof``, ``path_interval``, ``waypoints``, ``eval``, ``evald``, ``evaldd``), so TOPP-RA
times it directly. Its ``cspl`` is a :class:`PiecewisePolynomial` with scipy ``PPoly``'s
``x`` / ``c`` layout, which :func:`retarget.timing.geometric.cubic_piece_range` and
:mod:`retarget.timing.jerk` read.

Importing scipy.interpolate costs about 0.25 s of ``irmt plan``'s start-up; this module
imports numpy only. Special cases as scipy's: two points give the straight line, three the
parabola through them.
"""

from __future__ import annotations

import numpy as np

from retarget.errors import InvalidTimingOptionError

__all__ = ["CubicSplinePath", "PiecewisePolynomial", "SplineInputError"]


class SplineInputError(InvalidTimingOptionError):
    """The points given to :class:`CubicSplinePath` cannot define a spline."""


class PiecewisePolynomial:
    """A piecewise polynomial in scipy ``PPoly`` layout: on ``[x[i], x[i+1]]`` the value is
    ``sum_k c[k, i] (t - x[i]) ** (K - k)`` (``c`` (K + 1, m, ...)), and outside ``[x[0],
    x[-1]]`` the end pieces extend (scipy's ``extrapolate=True``).

    ``x`` (m + 1,) are the breakpoints (increasing, in the path parameter's unit),
    ``c[k, i, j]`` the coefficient of column j. Arrays are stored as given (not copied)."""

    __slots__ = ("_by_power", "c", "x")

    def __init__(self, c: np.ndarray, x: np.ndarray):
        self.c = c
        self.x = x
        self._by_power = None  # c[k] as contiguous (m, ...) arrays, made on the first call

    def __call__(self, t, nu: int = 0) -> np.ndarray:
        """The ``nu``-th derivative (``nu`` >= 0) at ``t`` (scalar or array): shape
        ``np.shape(t) + c.shape[2:]``. The piece of a point on a breakpoint is the one to its
        right (the last piece holds ``x[-1]``), as scipy's. The sums run in scipy's order
        (ascending powers), so the values are scipy's to the last bit."""
        if nu < 0:
            raise SplineInputError(f"derivative order nu must be >= 0, got {nu!r}")
        t = np.asarray(t, float)
        c = self.c
        k_max = c.shape[0] - 1
        if nu > k_max:
            return np.zeros(t.shape + c.shape[2:])
        i, tau = self._locate(t)
        return self._at(i, tau, nu)

    def _locate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The piece of each point of ``t`` (an array) and the offset in it (shaped to
        broadcast against a coefficient row)."""
        c = self.c
        i = np.searchsorted(self.x, t, side="right") - 1
        i = np.minimum(np.maximum(i, 0), c.shape[1] - 1)  # np.clip's, cheaper for ints
        return i, (t - self.x[i]).reshape(t.shape + (1,) * (c.ndim - 2))

    def _at(self, i: np.ndarray, tau: np.ndarray, nu: int) -> np.ndarray:
        """The ``nu``-th derivative at the points located by :meth:`_locate` (``nu`` at most
        the degree)."""
        c = self.c
        k_max = c.shape[0] - 1
        if self._by_power is None:
            self._by_power = [np.ascontiguousarray(ck) for ck in c]
        by_power = self._by_power
        # Ascending powers, accumulated as scipy's evaluate: c[K-p] * tau**(p-nu) * p!/(p-nu)!
        # (one contiguous gather per power and in-place products: faster than scipy's PPoly
        # on a thousand points).
        out = None
        z = None
        for p in range(nu, k_max + 1):
            term = by_power[k_max - p].take(i, axis=0)
            if z is not None:
                term *= z
            if nu:
                pref = 1.0
                for f in range(p, p - nu, -1):
                    pref *= f
                term *= pref
            if out is None:
                out = term
            else:
                out += term
            z = tau if z is None else z * tau
        return out

    def derivative(self, nu: int = 1) -> PiecewisePolynomial:
        """The ``nu``-th derivative as a piecewise polynomial of degree K - nu (as ``PPoly``)."""
        if nu < 0:
            raise SplineInputError(f"derivative order nu must be >= 0, got {nu!r}")
        if nu == 0:
            return PiecewisePolynomial(self.c.copy(), self.x)
        k1 = self.c.shape[0]
        if nu >= k1:
            return PiecewisePolynomial(np.zeros((1, *self.c.shape[1:])), self.x)
        c = self.c[:-nu].copy()
        n = c.shape[0]
        for k in range(n):
            pref = 1.0
            for f in range(n - k + nu - 1, n - k - 1, -1):
                pref *= f
            c[k] *= pref
        return PiecewisePolynomial(c, self.x)


def _knot_slopes(x: np.ndarray, dx: np.ndarray, y: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """(M, ...) first derivatives at the knots of the not-a-knot spline (M >= 4), from the
    tridiagonal system scipy's ``CubicSpline`` solves (same rows, same right-hand side)."""
    n = len(x)
    shape = (n - 1,) + (1,) * (y.ndim - 1)
    dxr = dx.reshape(shape)
    lower = np.empty(n - 1)  # entry (i + 1, i)
    diag = np.empty(n)
    upper = np.empty(n - 1)  # entry (i, i + 1)
    diag[1:-1] = 2.0 * (dx[:-1] + dx[1:])
    upper[1:] = dx[:-1]
    lower[:-1] = dx[1:]
    b = np.empty_like(y)
    b[1:-1] = 3.0 * (dxr[1:] * slope[:-1] + dxr[:-1] * slope[1:])
    d = x[2] - x[0]
    diag[0] = dx[1]
    upper[0] = d
    b[0] = ((dxr[0] + 2 * d) * dxr[1] * slope[0] + dxr[0] ** 2 * slope[1]) / d
    d = x[-1] - x[-3]
    diag[-1] = dx[-2]
    lower[-1] = d
    b[-1] = (dxr[-1] ** 2 * slope[-2] + (2 * d + dxr[-1]) * dxr[-2] * slope[-1]) / d
    return _tridiagonal_solve(lower, diag, upper, b)


def _tridiagonal_solve(
    lower: np.ndarray, diag: np.ndarray, upper: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """Solve the tridiagonal system (``b`` (M, ...), one right-hand side per column) by
    Gaussian elimination with partial pivoting between neighbouring rows, the operations of
    LAPACK's banded LU (``gbsv``, which scipy's ``CubicSpline`` calls): the not-a-knot end rows
    are not diagonally dominant, so elimination without pivoting could divide by ~0.

    Python floats, not numpy rows: each row costs a few float operations per column, where a
    numpy row operation costs about a microsecond (M is 30 to 300 here)."""
    n = len(diag)
    d = diag.tolist()
    du = [*upper.tolist(), 0.0]
    dl = lower.tolist()
    du2 = [0.0] * n  # fill-in two right of the diagonal after a row swap
    shape = b.shape
    rows = b.reshape(n, -1).tolist()
    for i in range(n - 1):
        r0, r1 = rows[i], rows[i + 1]
        if abs(d[i]) >= abs(dl[i]):  # no swap
            if d[i] == 0.0:
                raise SplineInputError("the spline's slope system is singular (repeated s?)")
            f = dl[i] / d[i]
            d[i + 1] -= f * du[i]
            rows[i + 1] = [v1 - f * v0 for v0, v1 in zip(r0, r1, strict=False)]
        else:  # swap rows i and i + 1
            f = d[i] / dl[i]
            d[i] = dl[i]
            tmp = d[i + 1]
            d[i + 1] = du[i] - f * tmp
            if i < n - 2:
                du2[i] = du[i + 1]
                du[i + 1] = -f * du[i + 1]
            du[i] = tmp
            rows[i] = r1
            rows[i + 1] = [v0 - f * v1 for v0, v1 in zip(r0, r1, strict=False)]
    if d[-1] == 0.0:
        raise SplineInputError("the spline's slope system is singular (repeated s?)")
    x2 = [v / d[-1] for v in rows[-1]]
    x1 = [(v - du[-2] * w) / d[-2] for v, w in zip(rows[-2], x2, strict=False)]
    out = [x2, x1]
    for i in range(n - 3, -1, -1):
        a, c, e = du[i], du2[i], d[i]
        x0 = [(v - a * w1 - c * w2) / e for v, w1, w2 in zip(rows[i], x1, x2, strict=False)]
        out.append(x0)
        x1, x2 = x0, x1
    return np.array(out[::-1], float).reshape(shape)


class CubicSplinePath:
    """The not-a-knot C² cubic spline through ``(ss_waypoints[i], waypoints[i])``: the path
    ``toppra.SplineInterpolator(ss_waypoints, waypoints)`` builds (see the module doc).

    ``ss_waypoints`` (M,) strictly increasing finite path parameters (e.g. [rad] of joint
    chord length); ``waypoints`` (M,) or (M, n) finite points, in their own units. A single
    point is a constant path. ``cspl``, ``cspld``, ``cspldd`` are the spline and its first
    two derivatives in s (:class:`PiecewisePolynomial`, scipy ``PPoly`` layout; the constant
    path has none). The inputs are copied."""

    def __init__(self, ss_waypoints, waypoints):
        s = np.array(ss_waypoints, float)
        y = np.array(waypoints, float)
        if s.ndim != 1 or y.ndim not in (1, 2) or y.shape[0] != s.shape[0] or len(s) < 1:
            raise SplineInputError(
                f"ss_waypoints must be (M,) and waypoints (M,) or (M, n) with M >= 1, got"
                f" shapes {s.shape} and {y.shape}"
            )
        if not (np.isfinite(s).all() and np.isfinite(y).all()):
            raise SplineInputError("ss_waypoints and waypoints must be finite (no NaN or inf)")
        dx = np.diff(s)
        if (dx <= 0).any():
            i = int(np.flatnonzero(dx <= 0)[0])
            raise SplineInputError(
                f"ss_waypoints must increase strictly: s[{i}] = {s[i]!r} >= s[{i + 1}] ="
                f" {s[i + 1]!r}; merge repeated points first"
            )
        self.ss_waypoints = s
        self._q_waypoints = y
        if len(s) == 1:
            self.cspl = self.cspld = self.cspldd = None
            return
        shape = (len(dx),) + (1,) * (y.ndim - 1)
        dxr = dx.reshape(shape)
        slope = np.diff(y, axis=0) / dxr
        n = len(s)
        if n == 2:  # not-a-knot at both ends of one piece: the straight line
            dydx = np.concatenate([slope, slope])
        elif n == 3:  # both not-a-knot conditions coincide: the parabola through the points
            A = np.array([[1.0, 1.0, 0.0], [dx[1], 2.0 * (dx[0] + dx[1]), dx[0]], [0.0, 1.0, 1.0]])
            b = np.stack([2 * slope[0], 3 * (dxr[0] * slope[1] + dxr[1] * slope[0]), 2 * slope[1]])
            dydx = np.linalg.solve(A, b.reshape(3, -1)).reshape(b.shape)
        else:
            dydx = _knot_slopes(s, dx, y, slope)
        # Hermite coefficients of each piece, as scipy's CubicHermiteSpline.
        t = (dydx[:-1] + dydx[1:] - 2 * slope) / dxr
        c = np.empty((4, n - 1, *y.shape[1:]))
        c[0] = t / dxr
        c[1] = (slope - dydx[:-1]) / dxr - t
        c[2] = dydx[:-1]
        c[3] = y[:-1]
        self.cspl = PiecewisePolynomial(c, s)
        self.cspld = self.cspl.derivative()
        self.cspldd = self.cspld.derivative()

    def orders(self, path_positions) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions and their first and second derivatives in s at ``path_positions`` (an
        array): ``(self(s, 0), self(s, 1), self(s, 2))``, the same values, with the pieces
        looked up once for the three (the three polynomials share their breakpoints)."""
        s = np.asarray(path_positions, float)
        if self.cspl is None:
            return self(s, 0), self(s, 1), self(s, 2)
        i, tau = self.cspl._locate(s)
        return self.cspl._at(i, tau, 0), self.cspld._at(i, tau, 0), self.cspldd._at(i, tau, 0)

    def __call__(self, path_positions, order: int = 0) -> np.ndarray:
        """Positions (``order`` 0) or their first / second derivatives in s at
        ``path_positions`` (scalar or array): shape ``np.shape(path_positions) + (n,)``."""
        if order not in (0, 1, 2):
            raise SplineInputError(f"order must be 0, 1 or 2, got {order!r}")
        if self.cspl is None:
            shape = np.shape(path_positions) + self._q_waypoints.shape[1:]
            if order:
                return np.zeros(shape)
            return np.broadcast_to(self._q_waypoints[0], shape).copy()
        return (self.cspl, self.cspld, self.cspldd)[order](path_positions)

    @property
    def dof(self) -> int:
        """Number of coordinates n (1 for (M,) waypoints)."""
        return 1 if self._q_waypoints.ndim == 1 else int(self._q_waypoints.shape[1])

    @property
    def path_interval(self) -> np.ndarray:
        """(2,) first and last path parameter."""
        return np.array([self.ss_waypoints[0], self.ss_waypoints[-1]])

    @property
    def duration(self) -> float:
        """Length of the path-parameter interval (toppra's name)."""
        return float(self.ss_waypoints[-1] - self.ss_waypoints[0])

    @property
    def waypoints(self) -> tuple[np.ndarray, np.ndarray]:
        """(ss_waypoints, waypoints), as given."""
        return self.ss_waypoints, self._q_waypoints

    def eval(self, ss_sam):
        return self(ss_sam, 0)

    def evald(self, ss_sam):
        return self(ss_sam, 1)

    def evaldd(self, ss_sam):
        return self(ss_sam, 2)
