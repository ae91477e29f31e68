"""The options of :func:`retarget.timing.toppra.time_parameterize` and the output-rate check."""

from __future__ import annotations

import math
from dataclasses import dataclass

from retarget.errors import InvalidTimingOptionError

__all__ = ["MAX_RATE_HZ", "TimingOptions", "check_rate", "is_finite_number"]

#: Highest output sampling rate [Hz] accepted. The trajectory is exact at any time
#: (``Trajectory.sample``); above the 1 kHz of the limit check the samples add nothing but
#: size (a 5 s plan at 1e5 Hz would write a plan.json of about 60 MB).
MAX_RATE_HZ = 1000.0


@dataclass(frozen=True)
class TimingOptions:
    """How :func:`retarget.timing.toppra.time_parameterize` times a path.

    ``speed`` in (0, 1] scales the velocity limits, and the acceleration limits by
    ``speed²`` (the trajectory at ``speed`` is the full-speed one slowed by ``1/speed``)
    unless ``acceleration_scale`` in (0, 1] is given. ``rate_hz`` [Hz] samples the returned
    trajectory (plus its end). ``merge_tolerance`` [rad or m, max norm]: closer consecutive
    points are merged. ``grid_per_segment``: TOPP-RA grid intervals per path segment, at least
    ``min_gridpoints`` and at most ``max_gridpoints`` in all (more: closer to time-optimal,
    slower); when the limits are exceeded between grid points enough to need time stretched by
    more than ``refine_stretch`` (None: never), TOPP-RA runs once more on a grid twice as
    fine. ``check_rate_hz`` [Hz] and ``tolerance`` (relative; position limits relative to the
    joint's range) define the final limit check. ``jerk_limit``: smooth the TOPP-RA profile
    into one whose joint jerks stay within the robot's jerk limits (``Robot.jerk_limits()``,
    times ``speed³``), checked at ``check_rate_hz`` with the other limits
    (:mod:`retarget.timing.jerk`); off, the accelerations are piecewise constant (they jump
    at the TOPP-RA grid points).
    """

    speed: float = 1.0
    acceleration_scale: float | None = None
    rate_hz: float = 100.0
    merge_tolerance: float = 1e-5
    grid_per_segment: int = 2
    refine_stretch: float | None = 1.05
    min_gridpoints: int = 40
    max_gridpoints: int = 400
    check_rate_hz: float = 1000.0
    tolerance: float = 1e-6
    jerk_limit: bool = False

    def __post_init__(self) -> None:
        def bad(name: str, expected: str) -> InvalidTimingOptionError:
            return InvalidTimingOptionError(
                f"TimingOptions.{name}={getattr(self, name)!r} is invalid: expected {expected}"
            )

        if not (is_finite_number(self.speed) and 0.0 < self.speed <= 1.0):
            raise bad("speed", "a number in (0, 1]")
        if self.acceleration_scale is not None and not (
            is_finite_number(self.acceleration_scale) and 0.0 < self.acceleration_scale <= 1.0
        ):
            raise bad("acceleration_scale", "None or a number in (0, 1]")
        check_rate(self.rate_hz, "TimingOptions.rate_hz")
        for name in ("check_rate_hz", "merge_tolerance", "tolerance"):
            v = getattr(self, name)
            if not (is_finite_number(v) and v > 0 and math.isfinite(v)):
                raise bad(name, "a finite number > 0")
        for name in ("grid_per_segment", "min_gridpoints", "max_gridpoints"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise bad(name, "an integer >= 1")
        if self.refine_stretch is not None and not (
            is_finite_number(self.refine_stretch) and self.refine_stretch >= 1.0
        ):
            raise bad("refine_stretch", "None or a number >= 1")
        if not isinstance(self.jerk_limit, bool):
            raise bad("jerk_limit", "True or False")
        if self.max_gridpoints < self.min_gridpoints:
            raise bad("max_gridpoints", f">= min_gridpoints ({self.min_gridpoints})")

    @property
    def velocity_scale(self) -> float:
        return float(self.speed)

    @property
    def accel_scale(self) -> float:
        s = self.acceleration_scale
        return float(self.speed) ** 2 if s is None else float(s)


def is_finite_number(v: object) -> bool:
    """Whether ``v`` is a finite int or float (a bool is not a number here)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_rate(rate_hz: object, name: str = "rate_hz") -> float:
    """``rate_hz`` as a float if it is a usable output rate: finite, > 0 and at most
    :data:`MAX_RATE_HZ`; otherwise :class:`InvalidTimingOptionError` naming ``name``.

    No lower floor is needed: every waypoint's time is among the samples whatever the rate
    (``Trajectory.waypoint_times``), so even ``1e-6`` Hz keeps the waypoints, the start and
    the end."""
    if not (is_finite_number(rate_hz) and rate_hz > 0):
        raise InvalidTimingOptionError(
            f"{name}={rate_hz!r} is invalid: expected a finite number of samples per second > 0"
        )
    if rate_hz > MAX_RATE_HZ:
        raise InvalidTimingOptionError(
            f"{name}={rate_hz!r} is above the cap of {MAX_RATE_HZ:g} Hz: the limits are checked"
            f" at 1 kHz and a higher rate only inflates the output (about 0.6 MB per second of"
            f" motion per 1 kHz); give at most {MAX_RATE_HZ:g}, or resample the trajectory in"
            f" memory with Trajectory.sample(rate_hz)"
        )
    return float(rate_hz)
