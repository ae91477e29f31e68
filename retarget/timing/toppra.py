"""Time-parameterization of a joint path with TOPP-RA, checked against every limit.

:func:`time_parameterize` takes a :class:`retarget.ik.JointPath` (its reached prefix) or an
(N, nq) array of configurations and returns a :class:`Trajectory` that starts and ends at rest
and respects the joint velocity limits (the URDF's, times ``speed``) and acceleration limits
(the robot description's, times ``speed²`` unless ``acceleration_scale`` is given). Steps:

1. One coordinate per velocity coordinate (a continuous joint's angle, unwrapped along the
   path); points closer than ``merge_tolerance`` [rad or m] to the previous kept point are
   merged (toppra returns NaN on nearly identical points).
2. The geometric path: a cubic spline through the points, parameterized by joint-space chord
   length s [rad]; if it overshoots a position limit between points (checked exactly on its
   cubic pieces), a shape-preserving PCHIP spline, which cannot, replaces it.
3. TOPP-RA (toppra, seidel solver, interpolation discretization) on a grid holding every knot,
   each segment cut in ``grid_per_segment`` parts: the path speed ṡ at the grid points.
4. The trajectory is TOPP-RA's own: constant path acceleration between grid points, so the
   positions lie exactly on the path and the joint accelerations ``q''(s) ṡ² + q'(s) s̈`` are
   quadratics in s whose maxima are exact; with the velocities' maxima (sampled 9 times an
   interval) they give the factor ``c ≥ 1`` by which time is stretched so that no limit is
   exceeded between grid points (``q(t / c)``, velocities ``/ c``, accelerations ``/ c²``;
   ``Trajectory.stretch``), raised further if the check below still finds an excess.
5. The result resampled at ``check_rate_hz`` (1 kHz) must hold every position, velocity and
   acceleration limit to ``tolerance`` (relative); otherwise :class:`TrajectoryLimitError`,
   never a violating trajectory.

Limits that TOPP-RA cannot meet (a joint that must move with a zero, non-finite or vanishing
limit) raise :class:`TimingInfeasibleError` naming the binding joint.
"""

from __future__ import annotations

import math

import numpy as np

from retarget.errors import InvalidTimingOptionError, TimingInfeasibleError, TrajectoryLimitError
from retarget.timing.coordinates import CoordinateMap, coordinate_map, joint_layout
from retarget.timing.geometric import GeometricPath, geometric_path
from retarget.timing.jerk import jerk_limited
from retarget.timing.limits import check_limits, clipper, require_limits
from retarget.timing.options import TimingOptions
from retarget.timing.sampling import sample_times
from retarget.timing.spline import CubicSplinePath
from retarget.timing.toppra_loader import toppra
from retarget.timing.trajectory import Trajectory, at_rest
from robots import Robot

__all__ = ["MAX_DURATION", "time_parameterize"]

#: Longest trajectory [s] accepted from TOPP-RA; beyond it the limits count as infeasible.
MAX_DURATION = 3600.0


class _Velocity(toppra.constraint.JointVelocityConstraint):
    """toppra's joint velocity constraint without the eager string formatting."""

    def _assert_valid_limits(self):
        self._format_string = ""


class _Acceleration(toppra.constraint.JointAccelerationConstraint):
    """toppra's joint acceleration constraint without the eager string formatting."""

    def __init__(self, alim):
        toppra.constraint.LinearConstraint.__init__(self)
        self.alim = np.array(alim, float)
        self.dof = self.alim.shape[0]
        self.set_discretization_type(toppra.constraint.DiscretizationType.Interpolation)
        self._format_string = ""
        self.identical = True


def _constraints(v: np.ndarray, a: np.ndarray):
    """toppra's joint velocity and acceleration constraints, built without the eager string
    formatting of their constructors (about 1.5 ms each); the pair for the same limits is
    built once (toppra reads a constraint's limits and never changes the object: every
    solve computes its parameters on its own path and grid)."""
    v = np.asarray(v, float)
    a = np.asarray(a, float)
    key = (v.tobytes(), a.tobytes())
    hit = _CONSTRAINTS.get(key)
    if hit is None:
        hit = (_Velocity(np.stack([-v, v], axis=1)), _Acceleration(np.stack([-a, a], axis=1)))
        if len(_CONSTRAINTS) >= 64:
            _CONSTRAINTS.clear()
        _CONSTRAINTS[key] = hit
    return hit


#: (v bytes, a bytes) -> the constraint pair of :func:`_constraints`.
_CONSTRAINTS: dict[tuple[bytes, bytes], tuple] = {}


class _Profile:
    """The TOPP-RA solution as a trajectory on the geometric path: between grid points the
    path acceleration is constant (s̈ = u_k, ṡ² linear in s), as TOPP-RA assumes, so the
    positions lie exactly on the path and the joint accelerations are exact quadratics in s.

    ``path`` is a cubic PPoly-backed path (``cspl`` of :class:`CubicSplinePath`, or PCHIP)
    whose knots are all grid points; ``sd`` (N + 1,) the path speeds at the grid points."""

    def __init__(self, path, grid: np.ndarray, sd: np.ndarray):
        self.path = path
        pp = path.cspl if hasattr(path, "cspl") else path.ppoly
        self.g = grid
        x = sd * sd
        ds = np.diff(grid)
        self.u = (x[1:] - x[:-1]) / (2.0 * ds)
        den = sd[:-1] + sd[1:]
        with np.errstate(divide="ignore"):
            dt = np.where(den > 0, 2.0 * ds / den, np.inf)
        self.t = np.concatenate([[0.0], np.cumsum(dt)])
        self.duration = float(self.t[-1])
        self.sd = sd
        self.pp = pp
        # Spline piece of every grid interval, and the interval in that piece's variable.
        j = np.searchsorted(pp.x, grid[:-1], side="right") - 1
        j = np.minimum(np.maximum(j, 0), len(pp.x) - 2)  # an int clip, without np.clip's checks
        self.piece = j
        self.sig0 = grid[:-1] - pp.x[j]
        self.sig1 = grid[1:] - pp.x[j]

    def __call__(self, ts: np.ndarray):
        """Positions, velocities, accelerations (K, n) at times ``ts`` (K,) [s]."""
        ts = np.clip(ts, 0.0, self.duration)
        k = np.minimum(
            np.maximum(np.searchsorted(self.t, ts, side="right") - 1, 0), len(self.g) - 2
        )
        tau = ts - self.t[k]
        u = self.u[k]
        sdk = self.sd[k]
        s = np.minimum(self.g[k] + sdk * tau + 0.5 * u * tau * tau, self.g[k + 1])
        sdot = np.maximum(sdk + u * tau, 0.0)
        p = self.path
        if isinstance(p, CubicSplinePath):
            X, d1, d2 = p.orders(s)  # the pieces looked up once for the three
        else:
            d1, X, d2 = p(s, 1), p(s, 0), p(s, 2)
        Xd = d1 * sdot[:, None]
        Xdd = d2 * (sdot * sdot)[:, None] + d1 * u[:, None]
        return X, Xd, Xdd

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Maxima (n,) of |joint velocity| and |joint acceleration| over the whole profile.

        Accelerations exactly: on each grid interval ``q''(s) ṡ² + q'(s) s̈`` is a quadratic
        in s (ends and vertex). Velocities ``|q'(s)| √(ṡ²(s))`` on 9 points an interval (the
        final check at ``check_rate_hz`` is what guarantees them)."""
        c = self.pp.c[:, self.piece, :]  # (4, N, n): a3 σ³ + a2 σ² + a1 σ + a0
        a3, a2, a1 = c[0], c[1], c[2]
        s0, s1 = self.sig0[:, None], self.sig1[:, None]
        u = self.u[:, None]
        x0 = (self.sd[:-1] ** 2)[:, None]
        X0 = x0 - 2 * u * s0  # ṡ² = X0 + 2 u σ
        A, B, C = 15 * a3 * u, 6 * a3 * X0 + 6 * a2 * u, 2 * a2 * X0 + a1 * u
        f0 = (A * s0 + B) * s0 + C
        f1 = (A * s1 + B) * s1 + C
        with np.errstate(divide="ignore", invalid="ignore"):
            sv = np.where(A != 0, -B / (2 * A), s0)
        inside = (sv > s0) & (sv < s1)
        fv = np.where(inside, (A * sv + B) * sv + C, 0.0)
        acc = np.maximum.reduce([np.abs(f0), np.abs(f1), np.abs(fv)]).max(axis=0)
        f = np.linspace(0.0, 1.0, 9)[None, :, None]
        sig = s0[:, None, :] + (s1 - s0)[:, None, :] * f  # (N, 9, 1)
        dq = (3 * a3[:, None, :] * sig + 2 * a2[:, None, :]) * sig + a1[:, None, :]
        x = np.maximum(X0[:, None, :] + 2 * u[:, None, :] * sig, 0.0)
        vel = (np.abs(dq) * np.sqrt(x)).max(axis=(0, 1))
        return vel, acc


def _grid(s: np.ndarray, o: TimingOptions, per_segment: int) -> np.ndarray:
    """Every knot of the path, each segment cut into ``per_segment`` equal parts, more (up to
    ``min_gridpoints`` intervals in all) for short paths, fewer (down to 1, at most
    ``max_gridpoints`` in all) for long ones."""
    n_seg = len(s) - 1
    m = per_segment
    m = max(m, math.ceil(o.min_gridpoints / n_seg))
    m = max(1, min(m, o.max_gridpoints // n_seg))
    f = np.arange(m) / m
    return np.append((s[:-1, None] + np.diff(s)[:, None] * f).ravel(), s[-1])


def _solve(vel, acc, geometric, grid) -> _Profile | None:
    """TOPP-RA on ``grid``: the profile, or None when it finds none (or an absurd one)."""
    solver = toppra.algorithm.TOPPRA(
        [vel, acc], geometric, gridpoints=grid, solver_wrapper="seidel"
    )
    with np.errstate(all="ignore"):
        solver.compute_parameterization(0.0, 0.0)
    data = solver.problem_data
    if data.return_code != toppra.algorithm.ParameterizationReturnCode.Ok or data.sd_vec is None:
        return None
    sd = np.asarray(data.sd_vec, float)
    if not np.isfinite(sd).all():
        return None
    profile = _Profile(geometric, grid, np.maximum(sd, 0.0))
    if not math.isfinite(profile.duration) or profile.duration > MAX_DURATION:
        return None
    return profile


def _binding_joint(names, path, grid, v, a) -> tuple[str, float]:
    """The joint whose limits allow the least path speed along the path: min over the grid of
    min(v_i / |q_i'(s)|, sqrt(a_i / |q_i''(s)|)); returns (name, that speed [1/s])."""
    d1 = np.abs(path(grid, 1))
    d2 = np.abs(path(grid, 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        sv = np.where(d1 > 1e-12, v / d1, np.inf)
        sa = np.where(d2 > 1e-12, np.sqrt(a / d2), np.inf)
    speed = np.minimum(sv, sa).min(axis=0)
    j = int(np.argmin(speed))
    return names[j], float(speed[j])


def _waypoint_rows(path, n_rows: int) -> np.ndarray:
    """Rows of the timed input that are waypoints: a JointPath's reached waypoints, else all."""
    if hasattr(path, "reached_dense") and hasattr(path, "waypoint_index"):
        n = int(path.reached_count)
        return np.asarray(path.waypoint_index, int)[:n]
    return np.arange(n_rows)


def time_parameterize(
    robot: Robot,
    path,
    options: TimingOptions | None = None,
    *,
    geometric: GeometricPath | None = None,
) -> Trajectory:
    """Time ``path`` (a :class:`retarget.ik.JointPath`, whose reached prefix is used, or an
    (N, nq) array of configurations) for ``robot`` with TOPP-RA; see the module doc.

    The samples hold every waypoint's time (``Trajectory.waypoint_times``) and lie within
    the position limits exactly (positions are clipped into them after interpolation; the
    clip moves them by at most ``tolerance`` of the range, else the trajectory is refused).
    With ``options.jerk_limit`` the TOPP-RA profile is smoothed into a jerk-bounded one on
    the same path (:mod:`retarget.timing.jerk`).

    Raises :class:`TimingInfeasibleError` (naming the binding joint) when the limits allow no
    motion along the path, :class:`InvalidTimingOptionError` for malformed input, and
    :class:`TrajectoryLimitError` rather than return a trajectory that breaks a limit.
    """
    o = options if options is not None else TimingOptions()
    if not isinstance(o, TimingOptions):
        raise InvalidTimingOptionError(f"options must be TimingOptions, got {type(o).__name__}")
    names = tuple(robot.joint_names)
    coords = coordinate_map(joint_layout(robot.model))
    # ``geometric``: the curve :func:`geometric_path` gave for this same path and options
    # (a caller that checked it already need not build it twice).
    geo = geometric if geometric is not None else geometric_path(robot, path, o)
    X, s = geo.X, geo.s
    v = np.asarray(robot.v_max, float) * o.velocity_scale
    a = np.asarray(robot.a_max, float) * o.accel_scale
    if len(X) < 2:
        return at_rest(X[0], coords, names, o.speed)

    moving = np.abs(X - X[0]).max(axis=0) > o.merge_tolerance
    require_limits(names, moving, np.ptp(X, axis=0), v, a, "the path")
    # A joint that does not move needs no limit: a large finite one keeps toppra's maths sane.
    v = np.where(moving, v, 1e6)
    a = np.where(moving, a, 1e6)

    grid, profile, stretch = _solve_refined(geo.spline, s, names, v, a, o)
    lo, hi = robot.angle_limits()
    wp_s = geo.row_s[_waypoint_rows(path, len(geo.row_s))]
    if o.jerk_limit:
        return jerk_limited(robot, profile, stretch, coords, names, o, v, a, wp_s, (lo, hi))
    knots = np.searchsorted(grid, s)  # every knot is a grid point (exactly)
    knot_t = profile.t[knots]
    wp_t0 = np.interp(wp_s, s, knot_t)  # waypoint rows are knots: exact
    return _checked_trajectory(robot, profile, stretch, coords, names, o, v, a, wp_t0, (lo, hi))


def _solve_refined(geometric, s: np.ndarray, names, v, a, o: TimingOptions):
    """TOPP-RA on the path ``geometric`` (knots ``s``) within the limits ``v``, ``a`` (nv,):
    the grid, the profile on it and the factor by which time must be stretched to keep the
    limits between grid points, on a grid twice as fine (once) when that factor exceeds
    ``o.refine_stretch``. Raises :class:`TimingInfeasibleError` when TOPP-RA finds no timing."""
    vel, acc = _constraints(v, a)
    per_segment = o.grid_per_segment
    while True:
        grid = _grid(s, o, per_segment)
        profile = _solve(vel, acc, geometric, grid)
        if profile is None:
            joint, speed = _binding_joint(names, geometric, grid, v, a)
            raise TimingInfeasibleError(
                f"TOPP-RA found no timing of the path within the limits (speed {o.speed},"
                f" acceleration scale {o.accel_scale}); the binding joint is {joint!r}, whose"
                f" velocity / acceleration limits allow a path speed of only {speed:.3g}"
                f" rad/s along the path: raise its limits or the speed scale",
                joint=joint,
            )
        d_max, dd_max = profile.bounds()
        stretch = max(1.0, float((d_max / v).max()), math.sqrt(float((dd_max / a).max())))
        finer = min(2 * per_segment, max(1, o.max_gridpoints // (len(s) - 1)))
        if o.refine_stretch is None or stretch <= o.refine_stretch or finer <= per_segment:
            break
        if per_segment > o.grid_per_segment:
            break  # refined once already
        # The limits are exceeded between grid points by more than refine_stretch allows:
        # solve again on a grid twice as fine (once), rather than slow the whole motion down.
        per_segment = finer
    return grid, profile, stretch


def _checked_trajectory(
    robot: Robot,
    profile: _Profile,
    stretch: float,
    coords,
    names,
    o: TimingOptions,
    v,
    a,
    wp_t0,
    limits,
) -> Trajectory:
    """The profile's trajectory (waypoints at the unstretched times ``wp_t0`` [s]), time
    stretched by ``stretch`` and further until it holds every limit at ``o.check_rate_hz``;
    :class:`TrajectoryLimitError` if it still does not."""
    lo, hi = limits
    for _ in range(4):
        traj = _trajectory(profile, stretch, coords, names, o, wp_t0 * stretch, (lo, hi))
        rep = check_limits(robot, traj, rate_hz=o.check_rate_hz, v_max=v, a_max=a)
        if rep.ok(0.0) or rep.position > o.tolerance:
            break
        # Between the 9 points an interval the velocity peaked higher: slow down that much.
        stretch *= max(rep.velocity, math.sqrt(rep.acceleration), 1.0) * (1.0 + 1e-9)
    if not rep.ok(o.tolerance) or _clip_excess(profile, lo, hi) > o.tolerance:
        raise TrajectoryLimitError(
            f"the timed trajectory breaks a limit at {o.check_rate_hz:g} Hz (position"
            f" {max(rep.position, _clip_excess(profile, lo, hi)):.3g} of the range at"
            f" {rep.position_joint}, velocity {rep.velocity:.6f}× at {rep.velocity_joint},"
            f" acceleration {rep.acceleration:.6f}× at {rep.acceleration_joint}); it is not"
            " returned"
        )
    return traj


def _clip_excess(profile: _Profile, lo: np.ndarray, hi: np.ndarray) -> float:
    """The largest excess of the unclipped path over a position limit, relative to the range
    (sampled at the grid points and the interval middles; ≤ 0 inside)."""
    finite = np.isfinite(lo) & np.isfinite(hi)
    if not finite.any():
        return -np.inf
    g = profile.g
    ss = np.concatenate([g, 0.5 * (g[1:] + g[:-1])])
    X = profile.path(ss, 0)[:, finite]
    span = (hi - lo)[finite]
    return float((np.maximum(lo[finite] - X, X - hi[finite]) / span).max())


def _trajectory(
    profile: _Profile,
    c: float,
    coords: CoordinateMap,
    names,
    o: TimingOptions,
    waypoint_times,
    limits,
) -> Trajectory:
    """The profile with time stretched by ``c``, sampled at ``o.rate_hz`` and at the
    waypoint times, positions clipped into the limits."""
    clip = clipper(*limits)

    def evaluate(ts: np.ndarray):
        X_, Xd_, Xdd_ = profile(np.asarray(ts, float) / c)
        return clip(X_), Xd_ / c, Xdd_ / (c * c)

    ts = sample_times(profile.duration * c, o.rate_hz, waypoint_times)
    Xs, Xd, Xdd = evaluate(ts)
    return Trajectory.from_positions(
        ts,
        Xs,
        Xd,
        Xdd,
        coords,
        names,
        speed=o.speed,
        stretch=c,
        waypoint_times=waypoint_times,
        evaluate=evaluate,
    )
