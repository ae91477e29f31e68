"""A jerk-bounded trajectory on the same path: TOPP-RA's time law smoothed by a moving average.

TOPP-RA's profile (:mod:`retarget.timing.toppra`) holds the path acceleration constant between grid
points, so the joint accelerations jump there and the jerk is unbounded. Torque-controlled
arms with jerk limits (Franka: 3750 to 10 000 rad/s³) reject such steps. This module keeps the
*path* (the same joint-space curve through the same waypoints, hence the same tool deviation)
and changes only the time law s(t):

    s_f(t) = (1 / T) ∫_{t−T}^{t} σ(τ) dτ,       σ(t) = s(t / c₀)  (TOPP-RA's law, stretched)

with σ at rest before 0 and after its end. The moving average (a FIR filter, Biagiotti &
Melchiorri's construction of jerk-limited profiles) gives, exactly,

    ṡ_f = (σ(t) − σ(t−T)) / T,   s̈_f = (σ̇(t) − σ̇(t−T)) / T,   s⃛_f = (σ̈(t) − σ̈(t−T)) / T,

so s_f starts and ends at rest with zero acceleration, is monotone (it never goes back along
the path), its acceleration is continuous and its jerk bounded by 2 max|σ̈| / T; the motion
lasts T longer. The joint jerk ``q''' ṡ³ + 3 q'' ṡ s̈ + q' s⃛`` is then bounded on a C² path
(the cubic spline; a PCHIP path, only C¹, cannot be jerk-bounded and is refused). Several
windows T (multiples of ``max 2 a_i / j_i``) are tried; for each, time is stretched by the
factor ``c ≥ 1`` that brings every velocity, acceleration and jerk within its limit, measured
at 2 kHz analytically; the shortest motion is kept, then checked at ``check_rate_hz`` (1 kHz)
with finite differences of the accelerations for the jerk.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from retarget.errors import TrajectoryLimitError
from retarget.timing.limits import check_limits, clipper
from retarget.timing.sampling import sample_times
from retarget.timing.trajectory import Trajectory
from robots import Robot

__all__ = ["JERK_WINDOWS", "jerk_limited", "sampled_jerk"]

log = logging.getLogger(__name__)

#: Windows T tried, as multiples of ``max_i 2 a_i / j_i`` [s] (the time a joint needs to turn
#: its acceleration from −a to +a at full jerk).
JERK_WINDOWS = (0.5, 1.0, 2.0, 4.0, 8.0)
#: Rate [Hz] of the analytic limit evaluation when choosing the window and the stretch.
_EVAL_HZ = 2000.0


class _Law:
    """TOPP-RA's time law s(τ) (piecewise quadratic in τ) with its derivatives and its
    integral, extended at rest before 0 and after the end."""

    def __init__(self, profile):
        self.tg = np.asarray(profile.t, float)
        self.g = np.asarray(profile.g, float)
        self.sd = np.asarray(profile.sd, float)
        self.u = np.asarray(profile.u, float)
        self.D = float(profile.duration)
        h = np.diff(self.tg)
        inc = self.g[:-1] * h + 0.5 * self.sd[:-1] * h**2 + self.u * h**3 / 6.0
        self.I = np.concatenate([[0.0], np.cumsum(inc)])
        self.S = float(self.g[-1])

    def __call__(self, tau: np.ndarray):
        """s, ṡ, s̈ and ∫₀^τ s at times ``tau`` (any real)."""
        tau = np.asarray(tau, float)
        tc = np.clip(tau, 0.0, self.D)
        k = np.clip(np.searchsorted(self.tg, tc, side="right") - 1, 0, len(self.u) - 1)
        h = tc - self.tg[k]
        g, sd, u = self.g[k], self.sd[k], self.u[k]
        s = np.minimum(g + sd * h + 0.5 * u * h * h, self.g[k + 1])
        v = np.maximum(sd + u * h, 0.0)
        acc = u.copy()
        integral = self.I[k] + g * h + 0.5 * sd * h * h + u * h**3 / 6.0
        before, after = tau < 0.0, tau > self.D
        v[before | after] = 0.0
        acc[before | after] = 0.0
        integral = np.where(before, 0.0, integral)
        integral = np.where(after, integral + self.S * (tau - self.D), integral)
        return s, v, acc, integral


class _Filtered:
    """The moving average of width ``T`` of σ(t) = s(t / c₀): s_f and its first three
    derivatives at times t [s] (before any further stretch)."""

    def __init__(self, law: _Law, c0: float, T: float):
        self.law, self.c0, self.T = law, float(c0), float(T)
        self.duration = law.D * self.c0 + self.T

    def __call__(self, t: np.ndarray):
        c0, T = self.c0, self.T
        s1, v1, a1, i1 = self.law(t / c0)
        s0, v0, a0, i0 = self.law((t - T) / c0)
        sf = c0 * (i1 - i0) / T
        sf = np.clip(sf, 0.0, self.law.S)
        sdf = (s1 - s0) / T
        sddf = (v1 - v0) / (c0 * T)
        sdddf = (a1 - a0) / (c0 * c0 * T)
        return sf, sdf, sddf, sdddf


def _joint(path, third, sf, sdf, sddf, sdddf):
    """Joint positions, velocities, accelerations and jerks (K, n) on ``path`` at the law."""
    d1 = path(sf, 1)
    d2 = path(sf, 2)
    d3 = third(sf)
    X = path(sf, 0)
    v = sdf[:, None]
    a = sddf[:, None]
    Xd = d1 * v
    Xdd = d2 * v * v + d1 * a
    Xddd = d3 * v**3 + 3.0 * d2 * v * a + d1 * sdddf[:, None]
    return X, Xd, Xdd, Xddd


def sampled_jerk(trajectory, rate_hz: float = 1000.0) -> np.ndarray:
    """(K − 1, nv) joint jerks [rad/s³ or m/s³] of ``trajectory`` sampled at ``rate_hz``:
    finite differences of its accelerations between consecutive samples."""
    s = trajectory.sample(rate_hz)
    return np.diff(s.qdd, axis=0) / np.diff(s.t)[:, None]


def jerk_limited(robot: Robot, profile, stretch, coords, names, o, v, a, waypoint_s, limits):
    """The jerk-bounded :class:`retarget.timing.trajectory.Trajectory` of TOPP-RA's
    ``profile`` (time stretched by ``stretch`` to meet ``v`` / ``a``, (nv,)), on the same
    path; see the module doc. ``waypoint_s`` (W,) are the waypoints' path parameters,
    ``limits`` the (lo, hi) position limits (nv,). Raises :class:`TrajectoryLimitError` when
    the path is not C² or the result still breaks a limit at ``o.check_rate_hz``."""
    path = profile.path
    cspl = getattr(path, "cspl", None)
    if cspl is None:
        raise TrajectoryLimitError(
            "a jerk limit needs a C² path, but this one is a PCHIP spline (the cubic spline"
            " through the IK points passes a position limit): plan without jerk_limit, or with"
            " a larger IK limit margin"
        )

    def third(s):
        return cspl(s, 3)

    j = np.asarray(robot.jerk_limits(), float) * o.speed**3
    moving = np.asarray(v) < 1e5  # timing gives non-moving joints huge limits
    j = np.where(moving, j, 1e12)
    if not np.all(np.isfinite(j) & (j > 0)):
        bad = int(np.flatnonzero(~(np.isfinite(j) & (j > 0)))[0])
        raise TrajectoryLimitError(
            f"joint {names[bad]!r} has jerk limit {j[bad]!r}: give it a positive jerk limit"
        )
    law = _Law(profile)
    base = float(np.max(np.where(moving, 2.0 * a / j, 0.0)))
    base = max(base, 1e-3)
    best = None
    for m in JERK_WINDOWS:
        f = _Filtered(law, stretch, m * base)
        ts = np.linspace(0.0, f.duration, max(8, math.ceil(f.duration * _EVAL_HZ) + 1))
        _, Xd, Xdd, Xddd = _joint(path, third, *f(ts))
        rv = float((np.abs(Xd) / v).max())
        ra = float((np.abs(Xdd) / a).max())
        rj = float((np.abs(Xddd) / j).max())
        c = max(1.0, rv, math.sqrt(ra), rj ** (1.0 / 3.0)) * (1.0 + 1e-6)
        total = f.duration * c
        if best is None or total < best[0]:
            best = (total, f, c)
    _, f, c = best
    clip = clipper(*limits)
    for _ in range(6):
        traj = _make(f, c, path, coords, names, o, clip, waypoint_s)
        rep = check_limits(robot, traj, rate_hz=o.check_rate_hz, v_max=v, a_max=a)
        rj = float((np.abs(sampled_jerk(traj, o.check_rate_hz)) / j).max())
        if rep.ok(0.0) and rj <= 1.0:
            return traj
        c *= max(rep.velocity, math.sqrt(rep.acceleration), rj ** (1.0 / 3.0), 1.0) * (1 + 1e-6)
    raise TrajectoryLimitError(
        f"the jerk-limited trajectory still breaks a limit at {o.check_rate_hz:g} Hz (velocity"
        f" {rep.velocity:.6f}×, acceleration {rep.acceleration:.6f}×, jerk {rj:.6f}×); it is"
        " not returned"
    )


def _make(f, c, path, coords, names, o, clip, waypoint_s) -> Trajectory:
    """The filtered law ``f`` with time stretched by ``c``, sampled, as a Trajectory."""
    S = f.law.S

    def evaluate(ts: np.ndarray):
        t = np.asarray(ts, float) / c
        sf, sdf, sddf, _ = f(t)
        d1 = path(sf, 1)
        X = clip(path(sf, 0))
        Xd = d1 * (sdf / c)[:, None]
        Xdd = path(sf, 2) * ((sdf / c) ** 2)[:, None] + d1 * (sddf / (c * c))[:, None]
        return X, Xd, Xdd

    duration = f.duration * c
    # Waypoint times: s_f is monotone; bisection for every waypoint at once.
    target = np.clip(np.asarray(waypoint_s, float), 0.0, S)
    lo = np.zeros_like(target)
    hi = np.full_like(target, f.duration)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        below = f(mid)[0] < target
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    wt = np.clip(hi * c, 0.0, duration)
    if len(wt):
        wt[0] = 0.0 if target[0] <= 0.0 else wt[0]
        wt[-1] = duration if target[-1] >= S else wt[-1]
    ts = sample_times(duration, o.rate_hz, wt)
    X, Xd, Xdd = evaluate(ts)
    return Trajectory.from_positions(
        ts,
        X,
        Xd,
        Xdd,
        coords,
        names,
        speed=o.speed,
        stretch=c,
        waypoint_times=wt,
        profile="jerk limited",
        evaluate=evaluate,
    )
