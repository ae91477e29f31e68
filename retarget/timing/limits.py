"""The limits a timed trajectory must hold: the check, the refusal of an unusable limit, and
the clip of positions into the position limits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from retarget.errors import TimingInfeasibleError
from retarget.timing.trajectory import Trajectory
from robots import Robot

__all__ = ["LimitReport", "check_limits", "clipper", "require_limits"]


@dataclass(frozen=True)
class LimitReport:
    """The worst use of each kind of limit over a trajectory, as ratios (1 = on the limit).

    ``position`` is the largest excess beyond a position limit relative to the joint's range
    (≤ 0 inside); ``velocity`` / ``acceleration`` the largest |value| / limit. ``*_joint``
    name where each is reached."""

    position: float
    position_joint: str
    velocity: float
    velocity_joint: str
    acceleration: float
    acceleration_joint: str

    def ok(self, tolerance: float = 1e-6) -> bool:
        return (
            self.position <= tolerance
            and self.velocity <= 1.0 + tolerance
            and self.acceleration <= 1.0 + tolerance
        )


def check_limits(
    robot: Robot,
    trajectory: Trajectory,
    *,
    rate_hz: float = 1000.0,
    v_max: np.ndarray | None = None,
    a_max: np.ndarray | None = None,
) -> LimitReport:
    """Resample ``trajectory`` at ``rate_hz`` and measure it against the robot's position
    limits and ``v_max`` / ``a_max`` (default the robot's, (nv,))."""
    s = trajectory.sample(rate_hz)
    names = tuple(robot.joint_names)
    v = np.asarray(robot.v_max if v_max is None else v_max, float)
    a = np.asarray(robot.a_max if a_max is None else a_max, float)
    lo, hi = robot.angle_limits()
    X = s.positions_nv()
    pos, pos_j = -np.inf, names[0] if names else ""
    finite = np.isfinite(lo) & np.isfinite(hi)
    if finite.any():
        span = (hi - lo)[finite]
        excess = np.maximum(lo[finite] - X[:, finite], X[:, finite] - hi[finite]) / span
        j = int(np.argmax(excess.max(axis=0)))
        pos, pos_j = float(excess[:, j].max()), names[int(np.flatnonzero(finite)[j])]
    rv = np.abs(s.qd) / v
    ra = np.abs(s.qdd) / a
    jv, ja = int(rv.max(axis=0).argmax()), int(ra.max(axis=0).argmax())
    return LimitReport(pos, pos_j, float(rv.max()), names[jv], float(ra.max()), names[ja])


def require_limits(names, moving, travel, v, a, where: str) -> None:
    """Raise :class:`TimingInfeasibleError` naming the first joint that ``moving`` (nv,) bool
    marks as moving (``travel`` (nv,) [rad or m] along ``where``) while its velocity limit
    ``v`` or acceleration limit ``a`` (nv,) is zero or not finite."""
    for lim, kind in ((v, "velocity"), (a, "acceleration")):
        bad = moving & ~(np.isfinite(lim) & (lim > 0))
        if bad.any():
            j = int(np.flatnonzero(bad)[0])
            raise TimingInfeasibleError(
                f"joint {names[j]!r} moves {float(travel[j]):.3g} along {where} but its"
                f" {kind} limit is {lim[j]!r}: give it a positive {kind} limit",
                joint=names[j],
            )


def clipper(lo: np.ndarray, hi: np.ndarray):
    """A function clipping (K, nv) positions into the finite position limits (in place)."""
    finite = np.flatnonzero(np.isfinite(lo) & np.isfinite(hi))
    if not finite.size:
        return lambda X: X
    lo_f, hi_f = lo[finite], hi[finite]

    def clip(X: np.ndarray) -> np.ndarray:
        X[:, finite] = np.minimum(np.maximum(X[:, finite], lo_f), hi_f)
        return X

    return clip
