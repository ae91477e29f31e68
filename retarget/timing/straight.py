"""The time-optimal timing of a straight joint-space motion, rest to rest, in closed form.

A straight segment ``x(s) = x0 + s Δ``, s in [0, 1] (Δ = ``pin.difference(q0, q1)``, so a
continuous joint goes the short way round, as the collision check interpolates it) under
box limits ``|ẋ_i| ≤ v_i`` and ``|ẍ_i| ≤ a_i`` has path-speed and path-acceleration limits

    ṡ ≤ V = min_i v_i / |Δ_i|,    |s̈| ≤ A = min_i a_i / |Δ_i|

that do not depend on s (x'(s) = Δ, x''(s) = 0). Time-optimal under them is bang–coast–bang:
accelerate at A, cruise at V, brake at A — a triangle when ``V² / A ≥ 1`` (the peak ṡ = √A
is reached at s = 1/2). This is exactly the profile TOPP-RA converges to on this path as its
grid is refined (TOPP-RA's maximal-velocity curve is the constant V, its controllable set is
bounded by the ±A parabolas), so the transit's straight segments are timed here rather than
by a TOPP-RA solve each (3–5 ms apiece, toppra's Python loop): the same curve, without the
discretisation, and every limit met with equality at worst.
``tests/retarget/timing/test_straight.py`` compares the two.

Not covered: jerk limits (:func:`time_straight` returns None; the caller times the segment
with TOPP-RA and :mod:`retarget.timing.jerk`).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from retarget.timing.coordinates import coordinate_map, joint_layout
from retarget.timing.limits import clipper, require_limits
from retarget.timing.options import TimingOptions
from retarget.timing.sampling import sample_times
from retarget.timing.trajectory import Trajectory, at_rest
from robots import Robot

__all__ = ["StraightProfile", "straight_profile", "time_straight"]


class StraightProfile:
    """The path parameter s(t) in [0, 1] of a rest-to-rest bang–coast–bang motion.

    ``A`` [1/s²] the path acceleration, ``V`` [1/s] the cruise speed actually reached
    (≤ the limit), ``t_a`` [s] the acceleration time, ``t_c`` [s] the cruise time; the
    duration is ``2 t_a + t_c``."""

    def __init__(self, V: float, A: float):
        if V * V >= A:  # the speed limit is never reached: a triangle
            t_a = math.sqrt(1.0 / A)
            V = A * t_a
            t_c = 0.0
        else:
            t_a = V / A
            t_c = (1.0 - V * t_a) / V
        self.A, self.V, self.t_a, self.t_c = float(A), float(V), float(t_a), float(t_c)
        self.duration = 2.0 * t_a + t_c

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s, ṡ, s̈) at times ``t`` [s] (clipped into [0, duration])."""
        A, V, t_a, t_c, T = self.A, self.V, self.t_a, self.t_c, self.duration
        t = np.clip(np.asarray(t, float), 0.0, T)
        s = np.empty_like(t)
        sd = np.empty_like(t)
        sdd = np.empty_like(t)
        up = t < t_a
        down = t > t_a + t_c
        mid = ~(up | down)
        s[up] = 0.5 * A * t[up] ** 2
        sd[up] = A * t[up]
        sdd[up] = A
        tm = t[mid] - t_a
        s[mid] = 0.5 * A * t_a * t_a + V * tm
        sd[mid] = V
        sdd[mid] = 0.0
        r = T - t[down]  # time left
        s[down] = 1.0 - 0.5 * A * r * r
        sd[down] = A * r
        sdd[down] = -A
        return s, sd, sdd


def straight_profile(delta: np.ndarray, v: np.ndarray, a: np.ndarray, names) -> StraightProfile:
    """The profile of the straight step ``delta`` (nv,) [rad or m] under the velocity and
    acceleration limits ``v``, ``a`` (nv,). Raises :class:`TimingInfeasibleError` (naming the
    joint) when a moving joint has a zero or non-finite limit."""
    moving = np.abs(delta) > 0.0
    require_limits(names, moving, np.abs(delta), v, a, "a straight segment")
    d = np.abs(delta[moving])
    V = float(np.min(v[moving] / d))
    A = float(np.min(a[moving] / d))
    return StraightProfile(V, A)


def time_straight(
    robot: Robot, q0: np.ndarray, q1: np.ndarray, options: TimingOptions | None = None
) -> Trajectory | None:
    """The time-optimal rest-to-rest trajectory along the straight joint-space segment
    ``q0`` → ``q1`` (nq,) for ``robot``'s velocity and acceleration limits (times the
    options' scales), sampled at ``options.rate_hz`` plus both ends
    (``waypoint_times`` = [0, T]). Returns None with ``options.jerk_limit`` (not covered:
    time the segment with :func:`retarget.timing.toppra.time_parameterize`)."""
    o = options if options is not None else TimingOptions()
    if o.jerk_limit:
        return None
    model = robot.model
    q0 = np.asarray(q0, float)
    q1 = np.asarray(q1, float)
    names = tuple(robot.joint_names)
    coords = coordinate_map(joint_layout(model))
    x0 = coords.angles(q0[None, :])[0]
    delta = np.asarray(pin.difference(model, q0, q1), float)
    if np.abs(delta).max() <= o.merge_tolerance:  # no motion: at rest, one sample
        return at_rest(coords.angles(q1[None, :])[0], coords, names, o.speed)
    v = np.asarray(robot.v_max, float) * o.velocity_scale
    a = np.asarray(robot.a_max, float) * o.accel_scale
    prof = straight_profile(delta, v, a, names)
    clip = clipper(*robot.angle_limits())  # the ends lie within them; rounding must not leave

    def evaluate(ts):
        s, sd, sdd = prof(np.atleast_1d(np.asarray(ts, float)))
        X = clip(x0[None, :] + s[:, None] * delta[None, :])
        return X, sd[:, None] * delta[None, :], sdd[:, None] * delta[None, :]

    T = prof.duration
    ts = sample_times(T, o.rate_hz, np.array([0.0, T]))
    X, Xd, Xdd = evaluate(ts)
    X[-1] = x0 + delta  # exactly the end configuration
    return Trajectory.from_positions(
        ts,
        X,
        Xd,
        Xdd,
        coords,
        names,
        speed=o.speed,
        waypoint_times=np.array([0.0, T]),
        evaluate=evaluate,
    )
