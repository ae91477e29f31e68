"""Timing a joint path: TOPP-RA, closed-form straight motions, jerk bounds, splines.

``time_parameterize(robot, path, options) -> Trajectory``: TOPP-RA on the spline through the
path (:mod:`.toppra`, on the curve of :mod:`.geometric`), checked against every limit
(:mod:`.limits`); :mod:`.straight` times a straight segment in closed form, :mod:`.jerk`
smooths a profile into a jerk-bounded one; :mod:`.trajectory` holds the timed result.
"""

from retarget.timing.coordinates import CoordinateMap, coordinate_map, joint_layout
from retarget.timing.geometric import GeometricPath, cubic_piece_range, geometric_path
from retarget.timing.jerk import JERK_WINDOWS, sampled_jerk
from retarget.timing.limits import LimitReport, check_limits, require_limits
from retarget.timing.options import MAX_RATE_HZ, TimingOptions, check_rate
from retarget.timing.sampling import sample_times
from retarget.timing.spline import CubicSplinePath, PiecewisePolynomial, SplineInputError
from retarget.timing.straight import StraightProfile, straight_profile, time_straight
from retarget.timing.toppra import MAX_DURATION, time_parameterize
from retarget.timing.trajectory import Trajectory

__all__ = [
    "JERK_WINDOWS",
    "MAX_DURATION",
    "MAX_RATE_HZ",
    "CoordinateMap",
    "CubicSplinePath",
    "GeometricPath",
    "LimitReport",
    "PiecewisePolynomial",
    "SplineInputError",
    "StraightProfile",
    "TimingOptions",
    "Trajectory",
    "check_limits",
    "check_rate",
    "coordinate_map",
    "cubic_piece_range",
    "geometric_path",
    "joint_layout",
    "require_limits",
    "sample_times",
    "sampled_jerk",
    "straight_profile",
    "time_parameterize",
    "time_straight",
]
