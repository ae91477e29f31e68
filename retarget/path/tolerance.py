"""The tool on its path: how far a timed trajectory leaves the reference between waypoints.

The reference between two consecutive Cartesian waypoints is the straight segment between
their positions and the slerp between their orientations (what the IK tracks, see
:func:`retarget.ik.dense_targets`). A trajectory's tool deviation is measured by forward
kinematics on the trajectory sampled at ``rate_hz`` (1 kHz): a sample between the times of
waypoints k and k + 1 (``Trajectory.waypoint_times``) is compared with segment k,

- position: its distance [m] to the segment (a point past the segment's end counts its
  distance to that end, so an overshoot past a corner is measured in full);
- orientation: the smallest rotation [rad] on the constrained axes, over the slerp, from the
  reference to the tool (``S log3(R_ref(u)ᵀ R_tool)``, ``S`` dropping free axes, as the IK's
  task error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from retarget.errors import PlanningError
from retarget.path.segment import segment_deviation, tool_poses, waypoint_arrays
from robots import Robot

__all__ = [
    "PathDeviation",
    "PathQuality",
    "PathTolerance",
    "PathToleranceError",
    "joint_margins",
    "measure_path",
    "path_deviation",
    "path_quality",
    "segment_deviation",
]


class PathToleranceError(PlanningError):
    """A path tolerance that cannot be used (not positive, not finite)."""


@dataclass(frozen=True)
class PathTolerance:
    """How far the tool may leave the reference between waypoints.

    ``position`` [m] (default 2 mm) from the straight segment; ``angle`` [rad] (default 2°) on
    the constrained rotation axes from the slerp; measured at ``rate_hz`` [Hz] on the timed
    trajectory. ``refine`` in (0, 1]: densification aims at ``refine`` × the tolerance on the
    spline (margin for what 8 checks an interval miss); ``max_rounds`` rounds of it at most.
    """

    position: float = 2e-3
    angle: float = math.radians(2.0)
    rate_hz: float = 1000.0
    refine: float = 0.8
    max_rounds: int = 6

    def __post_init__(self) -> None:
        for name in ("position", "angle", "rate_hz"):
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not (math.isfinite(v) and v > 0)
            ):
                raise PathToleranceError(
                    f"PathTolerance.{name}={v!r} is invalid: give a finite number > 0"
                    f" ({'[m]' if name == 'position' else '[rad]' if name == 'angle' else '[Hz]'})"
                )
        if not (isinstance(self.refine, (int, float)) and 0 < self.refine <= 1):
            raise PathToleranceError(
                f"PathTolerance.refine={self.refine!r}: give a number in (0, 1]"
            )
        if (
            isinstance(self.max_rounds, bool)
            or not isinstance(self.max_rounds, int)
            or (self.max_rounds < 0)
        ):
            raise PathToleranceError(
                f"PathTolerance.max_rounds={self.max_rounds!r}: give an integer >= 0"
            )

    def to_json(self) -> dict:
        return {
            "position_m": float(self.position),
            "angle_rad": float(self.angle),
            "angle_deg": math.degrees(self.angle),
            "rate_hz": float(self.rate_hz),
        }


@dataclass(frozen=True)
class PathDeviation:
    """The worst tool deviation of a trajectory from its reference between waypoints.

    ``position`` [m] and ``angle`` [rad, constrained axes], each with the segment (from
    waypoint ``*_segment`` to the next) and the time [s] where it is reached; ``samples``
    the number of samples measured (at ``rate_hz`` [Hz]). NaN when nothing was measured.
    """

    position: float
    angle: float
    position_segment: int = -1
    angle_segment: int = -1
    position_time: float = math.nan
    angle_time: float = math.nan
    samples: int = 0
    rate_hz: float = 1000.0

    def within(self, tolerance: PathTolerance) -> bool:
        """Both worst deviations within ``tolerance`` (False when not measured)."""
        return bool(self.position <= tolerance.position and self.angle <= tolerance.angle)

    def to_json(self) -> dict:
        def f(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "position_m": f(self.position),
            "angle_rad": f(self.angle),
            "angle_deg": f(math.degrees(self.angle)) if math.isfinite(self.angle) else None,
            "position_segment": int(self.position_segment),
            "angle_segment": int(self.angle_segment),
            "position_time_s": f(self.position_time),
            "angle_time_s": f(self.angle_time),
            "samples": int(self.samples),
            "rate_hz": float(self.rate_hz),
        }


def path_deviation(robot: Robot, path, trajectory, rate_hz: float = 1000.0) -> PathDeviation:
    """The worst deviation of ``trajectory`` (a :class:`retarget.timing.Trajectory` with its
    ``waypoint_times``) from the reference of ``path`` (the
    :class:`retarget.path.waypoints.CartesianPath` it was planned on) between the waypoints it
    passes, measured by FK at ``rate_hz`` [Hz] (see the module doc)."""
    return measure_path(robot, path, trajectory, rate_hz)[0]


def measure_path(robot: Robot, path, trajectory, rate_hz: float):
    """(PathDeviation, the trajectory sampled at ``rate_hz``)."""
    wt = getattr(trajectory, "waypoint_times", None)
    if wt is None:
        raise PathToleranceError(
            "the trajectory carries no waypoint_times: time it with"
            " retarget.timing.toppra.time_parameterize from a JointPath"
        )
    wt = np.asarray(wt, float)
    W = len(wt)
    s = trajectory.sample(rate_hz)
    if W < 2:
        return PathDeviation(0.0, 0.0, samples=0, rate_hz=rate_hz), s
    # Only between the first and the last waypoint: a phased plan's transit and retreat
    # have no Cartesian reference.
    inside = (s.t >= wt[0]) & (s.t <= wt[-1])
    t = s.t[inside]
    p, R = tool_poses(robot, s.q[inside])
    P, Rw, free = waypoint_arrays(path, W)
    seg = np.minimum(np.maximum(np.searchsorted(wt, t, side="right") - 1, 0), W - 2)
    dpos, dang = segment_deviation(p, R, seg, P, Rw, free)
    ip, ia = int(np.argmax(dpos)), int(np.argmax(dang))
    dev = PathDeviation(
        position=float(dpos[ip]),
        angle=float(dang[ia]),
        position_segment=int(seg[ip]),
        angle_segment=int(seg[ia]),
        position_time=float(t[ip]),
        angle_time=float(t[ia]),
        samples=len(t),
        rate_hz=float(rate_hz),
    )
    return dev, s


def joint_margins(robot: Robot, sampled) -> tuple[float, float, str]:
    """The smallest distance of a limited joint to its nearer position limit over the
    samples of ``sampled`` (a Trajectory): ([rad or m], as a fraction of that joint's range,
    joint name); (inf, inf, "") when no joint has finite limits."""
    lo, hi = robot.angle_limits()
    finite = np.isfinite(lo) & np.isfinite(hi)
    if not finite.any():
        return math.inf, math.inf, ""
    X = sampled.positions_nv()[:, finite]
    m = np.minimum(X - lo[finite], hi[finite] - X).min(axis=0)
    frac = m / (hi - lo)[finite]
    j = int(np.argmin(frac))
    name = np.asarray(robot.joint_names)[finite][j]
    return float(m[j]), float(frac[j]), str(name)


@dataclass(frozen=True, eq=False)
class PathQuality:
    """How well a timed plan keeps to its path and away from its limits (plan.json fields).

    ``deviation`` against ``tolerance`` (the tool between waypoints, at 1 kHz);
    ``margin`` [rad or m] the smallest distance of a joint to a position limit over the
    trajectory at 1 kHz, ``margin_fraction`` that distance over the joint's range,
    ``margin_joint`` its name, ``margin_default`` the fraction the IK keeps by default;
    ``profile`` the trajectory's acceleration profile ("piecewise constant" or "jerk
    limited"), ``jerk_limits`` [rad/s³] (nv,) when jerk-limited; ``rows_added`` the IK
    sub-waypoints added to keep the tolerance."""

    tolerance: PathTolerance
    deviation: PathDeviation
    margin: float
    margin_fraction: float
    margin_joint: str
    margin_default: float
    profile: str
    rows_added: int = 0
    jerk_limits: tuple[float, ...] | None = None
    jerk_requested: bool = False
    jerk_note: str = ""

    @property
    def jerk_ok(self) -> bool:
        """A jerk limit, when asked for, was met (the profile is "jerk limited")."""
        return not self.jerk_requested or self.profile == "jerk limited"

    @property
    def ok(self) -> bool:
        return self.deviation.within(self.tolerance) and self.jerk_ok

    def failure(self) -> dict | None:
        """None when within the tolerance, else the plan's failure (reason "path_tolerance",
        the waypoint that ends the worst segment)."""
        if self.ok:
            return None
        if not self.jerk_ok:
            return {
                "waypoint": -1,
                "reason": "jerk_limit",
                "detail": f"no jerk-bounded timing of this path: {self.jerk_note}",
            }
        d, t = self.deviation, self.tolerance
        if d.position > t.position:
            what = (
                f"the tool leaves the straight segment from waypoint {d.position_segment} by"
                f" {d.position * 1e3:.3g} mm at t = {d.position_time:.3f} s (tolerance"
                f" {t.position * 1e3:.3g} mm)"
            )
            k = d.position_segment
        else:
            what = (
                f"the tool turns {math.degrees(d.angle):.3g}° away from the reference after"
                f" waypoint {d.angle_segment} at t = {d.angle_time:.3f} s (tolerance"
                f" {math.degrees(t.angle):.3g}°)"
            )
            k = d.angle_segment
        return {
            "waypoint": int(k) + 1,
            "reason": "path_tolerance",
            "detail": what + "; loosen PlanOptions.path_tolerance or use more points",
        }

    def to_json(self) -> dict:
        """``path_tolerance``, ``path_deviation``, ``joint_margin`` and ``accelerations``."""

        def f(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        acc = {
            "profile": self.profile,
            "note": (
                "accelerations are piecewise constant along the path (TOPP-RA): they jump"
                " between samples, jerk is unbounded; plan with jerk_limit for a jerk-bounded"
                " trajectory"
                if self.profile == "piecewise constant"
                else "jerk-bounded: every joint jerk within jerk_limits at 1 kHz"
            ),
            "jerk_limits": None if self.jerk_limits is None else list(self.jerk_limits),
        }
        return {
            "path_tolerance": self.tolerance.to_json(),
            "path_deviation": {**self.deviation.to_json(), "within": self.ok},
            "joint_margin": {
                "smallest": f(self.margin),
                "smallest_fraction": f(self.margin_fraction),
                "joint": self.margin_joint,
                "default_fraction": float(self.margin_default),
            },
            "accelerations": acc,
        }


def path_quality(
    robot: Robot,
    path,
    trajectory,
    tolerance,
    timing_options,
    ik_options,
    rows_added=0,
    jerk_note="",
) -> PathQuality:
    """The :class:`PathQuality` of ``trajectory`` (with its ``waypoint_times``) on ``path``:
    the tool's deviation between the waypoints and the smallest joint margin over the whole
    trajectory, both at ``tolerance.rate_hz`` (1 kHz)."""
    deviation, sampled = measure_path(robot, path, trajectory, tolerance.rate_hz)
    margin, fraction, joint = joint_margins(robot, sampled)
    jerk = None
    if trajectory.profile == "jerk limited":
        jerk = tuple(float(x) for x in robot.jerk_limits() * timing_options.speed**3)
    return PathQuality(
        tolerance=tolerance,
        deviation=deviation,
        margin=margin,
        margin_fraction=fraction,
        margin_joint=joint,
        margin_default=float(ik_options.limit_margin_fraction),
        profile=trajectory.profile,
        rows_added=rows_added,
        jerk_limits=jerk,
        jerk_requested=bool(timing_options.jerk_limit),
        jerk_note=jerk_note,
    )
