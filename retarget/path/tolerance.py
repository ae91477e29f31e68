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

:func:`keep_on_path` gets a plan within the tolerance by densifying the joint path where the
timed curve leaves the reference: the curve TOPP-RA times is a cubic spline in joint space
through the IK's dense points (4 cm / 0.15 rad apart), and between them its Cartesian image
bows away from the straight segment (and overshoots where the path turns). The spline is
checked at 8 points an interval against its segment (cheap: the trajectory's positions lie on
it exactly, whatever the timing), and every interval that deviates by more than ``refine``
× the tolerance gets a Cartesian sub-waypoint at its middle, solved by the IK from the
spline's own point there; this repeats (at most ``max_rounds`` times) until the curve keeps
the tolerance. The timed trajectory is then measured at 1 kHz. Numbers (Table VII grid, every
built-in arm) are in ``benchmarks/path_tolerance.py``.
"""

from __future__ import annotations

import logging
import math
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from retarget.errors import PlanningError
from retarget.identity_cache import IdentityCache

__all__ = [
    "OnPath",
    "PathDeviation",
    "PathQuality",
    "PathTolerance",
    "PathToleranceError",
    "curve_deviation",
    "densify",
    "joint_margins",
    "keep_on_path",
    "path_deviation",
    "path_quality",
    "segment_deviation",
]

log = logging.getLogger(__name__)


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


# --- the measure ---------------------------------------------------------------------------

#: Slerp parameters tried for the orientation deviation on a turning segment (plus the
#: position's projection).
_SLERP_STEPS = np.linspace(0.0, 1.0, 5)


def _golden(err, u_best, f_best, sel, iterations: int = 14) -> np.ndarray:
    """The minimum of ``err(w, sel)`` (the distance at slerp parameters ``w`` of the entries
    ``sel``) near ``u_best[sel]``: a golden-section search on ``u_best ± 0.25`` (one
    evaluation an iteration; the interval shrinks 0.618× each), never above ``f_best``."""
    u0 = u_best[sel]
    a, b = np.clip(u0 - 0.25, 0, 1), np.clip(u0 + 0.25, 0, 1)
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = err(c, sel), err(d, sel)
    for _ in range(iterations):
        left = fc < fd  # the minimum lies in [a, d]
        a_n, b_n = np.where(left, a, c), np.where(left, d, b)
        c_n = np.where(left, b_n - g * (b_n - a_n), d)
        d_n = np.where(left, c, a_n + g * (b_n - a_n))
        f_new = err(np.where(left, c_n, d_n), sel)
        fc, fd = np.where(left, f_new, fd), np.where(left, fc, f_new)
        a, b, c, d = a_n, b_n, c_n, d_n
    return np.minimum(f_best[sel], np.minimum(fc, fd))


def _log3(M: np.ndarray) -> np.ndarray:
    """log3 of a stack (K, 3, 3) of rotations: (K, 3) rotation vectors (accurate away from
    a half turn, which no deviation measured here comes near)."""
    w = 0.5 * np.stack(
        [M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0], M[:, 1, 0] - M[:, 0, 1]], axis=1
    )
    sin = np.linalg.norm(w, axis=1)
    cos = 0.5 * (M[:, 0, 0] + M[:, 1, 1] + M[:, 2, 2] - 1.0)
    theta = np.arctan2(sin, cos)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(sin > 1e-12, theta / sin, 1.0)
    return w * f[:, None]


def _exp3(w: np.ndarray) -> np.ndarray:
    """exp3 of a stack (K, 3) of rotation vectors: (K, 3, 3) (Rodrigues,
    ``cos θ I + sinc θ [w]× + (1 − cos θ)/θ² w wᵀ``)."""
    theta = np.sqrt(np.einsum("ij,ij->i", w, w))
    small = theta < 1e-6
    t = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(t) / t)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(t)) / (t * t))
    c = np.where(small, 1.0 - theta**2 / 2.0, np.cos(t))
    R = b[:, None, None] * (w[:, :, None] * w[:, None, :])
    R[:, 0, 0] += c
    R[:, 1, 1] += c
    R[:, 2, 2] += c
    aw = a[:, None] * w
    R[:, 0, 1] -= aw[:, 2]
    R[:, 1, 0] += aw[:, 2]
    R[:, 0, 2] += aw[:, 1]
    R[:, 2, 0] -= aw[:, 1]
    R[:, 1, 2] -= aw[:, 0]
    R[:, 2, 1] += aw[:, 0]
    return R


def segment_deviation(
    p: np.ndarray,
    R: np.ndarray,
    seg: np.ndarray,
    P: np.ndarray,
    Rw: np.ndarray,
    free_axes: np.ndarray | None,
    refine: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Deviation of tool poses from their segments.

    ``p`` (K, 3) [m] and ``R`` (K, 3, 3): tool positions and rotations (base frame);
    ``seg`` (K,) the segment of each (from waypoint ``seg`` to ``seg + 1``); ``P`` (W, 3)
    and ``Rw`` (W, 3, 3) the waypoints' positions and rotations; ``free_axes`` (3,) bool
    (tool-frame rotation axes left free) or None. Returns (K,) position deviations [m] and
    (K,) angle deviations [rad] on the constrained axes (see the module doc). On a turning
    segment the angle is minimised over the slerp by a golden-section search (to about 1e-4
    of the segment's turn) where it may be the worst; elsewhere, and everywhere without
    ``refine``, it is an upper bound from a few candidate slerp parameters."""
    a, b = P[seg], P[seg + 1]
    ab = b - a
    L2 = np.einsum("ij,ij->i", ab, ab)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(L2 > 1e-18, np.einsum("ij,ij->i", p - a, ab) / L2, 0.0)
    u = np.clip(u, 0.0, 1.0)
    dpos = np.linalg.norm(p - (a + u[:, None] * ab), axis=1)
    keep = np.ones(3, bool) if free_axes is None else ~np.asarray(free_axes, bool)
    Ra = Rw[seg]
    RaT_R = np.transpose(Ra, (0, 2, 1)) @ R
    best = np.linalg.norm(_log3(RaT_R)[:, keep], axis=1)  # u = 0
    rel_w = _log3(np.transpose(Rw[:-1], (0, 2, 1)) @ Rw[1:])  # per segment, (W - 1, 3)
    turning = np.linalg.norm(rel_w, axis=1) > 1e-9
    idx = np.flatnonzero(turning[seg])
    if idx.size:
        rel = rel_w[seg[idx]]
        M = RaT_R[idx]

        def err(w: np.ndarray, sub=slice(None)) -> np.ndarray:
            Eu = _exp3(w[:, None] * rel[sub])  # Ra⁻¹ R_ref(u)
            return np.linalg.norm(_log3(np.transpose(Eu, (0, 2, 1)) @ M[sub])[:, keep], axis=1)

        # Candidates: a grid, the position's projection, the rotation's own projection on the
        # geodesic (exact for a tool on it); each gives an upper bound of the distance.
        Mt = _log3(M)
        u_rot = np.clip(np.einsum("ij,ij->i", Mt, rel) / np.einsum("ij,ij->i", rel, rel), 0, 1)
        cands = [np.full(idx.size, uu) for uu in _SLERP_STEPS] + [u[idx], u_rot]
        vals = np.array([err(c) for c in cands])
        k = np.argmin(vals, axis=0)
        u_best = np.array(cands)[k, np.arange(idx.size)]
        f_best = vals[k, np.arange(idx.size)]
        best[idx] = np.minimum(best[idx], f_best)
        if refine:
            # A golden-section search around the best candidate, where the bound is within a
            # factor 2 of the largest (the others cannot hold the worst deviation), then the
            # rest if the worst fell below their bounds.
            top = np.flatnonzero(f_best >= 0.5 * f_best.max())
            rest = np.flatnonzero(f_best < 0.5 * f_best.max())
            best[idx[top]] = _golden(err, u_best, f_best, top)
            if rest.size and best[idx[top]].max() < f_best[rest].max():
                best[idx[rest]] = _golden(err, u_best, f_best, rest)
    return dpos, best


def _tool_poses(robot, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tool positions (K, 3) and rotations (K, 3, 3) at configurations Q (K, nq)."""
    model, fid = robot.model, robot.tool_frame_id
    data = _fk_data(model)
    fk, update = pin.forwardKinematics, pin.updateFramePlacement
    Q = np.asarray(Q, float)
    if not len(Q):
        return np.empty((0, 3)), np.empty((0, 3, 3))
    # A row equal to the one before (a dwell: the arm still while the gripper acts) repeats
    # its pose: forward kinematics once per distinct run.
    new = np.ones(len(Q), bool)
    new[1:] = np.any(Q[1:] != Q[:-1], axis=1)
    distinct = Q[new] if not new.all() else Q
    # One pinocchio call for FK and one for the tool frame a row, the pose read back as one
    # 4x4 array (``homogeneous``: the same doubles as ``translation`` and ``rotation``); the
    # rows' Python-side cost is most of this function's.
    out = []
    keep = out.append
    for q in distinct:
        fk(model, data, q)
        keep(update(model, data, fid).homogeneous)
    H = np.array(out)
    if len(distinct) < len(Q):
        H = H[np.cumsum(new) - 1]
    return np.ascontiguousarray(H[:, :3, 3]), np.ascontiguousarray(H[:, :3, :3])


def _fk_data(model) -> pin.Data:
    """This thread's pinocchio Data for ``model``, made once (``_tool_poses`` overwrites every
    quantity it reads, the joint placements and the tool frame's, on each row)."""
    cache = getattr(_FK_DATA, "cache", None)
    if cache is None:
        cache = _FK_DATA.cache = IdentityCache(8)  # a handful of robots at a time
    return cache.fetch((model,), model.createData)


#: Per thread, an IdentityCache of each model's Data.
_FK_DATA = threading.local()


def _waypoint_arrays(path, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    H = np.array([T.homogeneous for T in path.poses[:n]])
    free = getattr(path, "free_axes", None)
    free = None if free is None or not np.any(free) else np.asarray(free, bool)
    return H[:, :3, 3], H[:, :3, :3], free


def path_deviation(robot, path, trajectory, rate_hz: float = 1000.0) -> PathDeviation:
    """The worst deviation of ``trajectory`` (a :class:`retarget.timing.toppra.Trajectory` with its
    ``waypoint_times``) from the reference of ``path`` (the
    :class:`retarget.path.waypoints.CartesianPath` it was planned on) between the waypoints it
    passes, measured by FK at ``rate_hz`` [Hz] (see the module doc)."""
    return _measure(robot, path, trajectory, rate_hz)[0]


def _measure(robot, path, trajectory, rate_hz: float):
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
    p, R = _tool_poses(robot, s.q[inside])
    P, Rw, free = _waypoint_arrays(path, W)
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


def joint_margins(robot, sampled) -> tuple[float, float, str]:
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


# --- densification -------------------------------------------------------------------------

_CHECKS = np.arange(1, 8) / 8.0  # where each spline interval is checked


def curve_deviation(robot, path, joint_path, geo) -> tuple[np.ndarray, np.ndarray]:
    """Per dense interval of ``joint_path`` (its reached rows), the worst position [m] and
    angle [rad] deviation of the spline ``geo`` (:func:`retarget.timing.toppra.geometric_path` of the
    same rows) from its segment, at 7 interior points of each interval."""
    Q = joint_path.reached_dense()
    n = len(Q) - 1
    if n < 1 or geo.spline is None:
        return np.zeros(max(n, 0)), np.zeros(max(n, 0))
    rs = geo.row_s
    ss = (rs[:-1, None] + np.diff(rs)[:, None] * _CHECKS[None, :]).ravel()
    X = geo(ss, 0)
    Qs = _configurations(robot, X)
    p, R = _tool_poses(robot, Qs)
    W = joint_path.reached_count
    wi = np.asarray(joint_path.waypoint_index, int)[:W]
    interval = np.repeat(np.arange(n), len(_CHECKS))
    seg = np.minimum(np.maximum(np.searchsorted(wi, interval, side="right") - 1, 0), W - 2)
    P, Rw, free = _waypoint_arrays(path, W)
    dpos, dang = segment_deviation(p, R, seg, P, Rw, free, refine=False)
    return dpos.reshape(n, -1).max(axis=1), dang.reshape(n, -1).max(axis=1)


def _configurations(robot, X: np.ndarray) -> np.ndarray:
    """(K, nv) joint coordinates to (K, nq) configurations."""
    if robot.model.nq == robot.model.nv:
        return np.asarray(X, float)
    from retarget.timing.coordinates import coordinate_map, joint_layout

    return coordinate_map(joint_layout(robot.model)).configurations(np.asarray(X, float))


def _margin_dips(robot, geo, ik_options, n_intervals: int) -> np.ndarray:
    """(n_intervals,) bool: the dense intervals where the cubic spline ``geo`` dips into the
    stated limit margin (``limit_margin_fraction`` of a joint's range; the IK's points keep
    a little more, ``retarget.ik.problem.SPLINE_SLACK``), exactly, per cubic piece."""
    from retarget.timing.geometric import cubic_piece_range

    out = np.zeros(n_intervals, bool)
    frac = float(ik_options.limit_margin_fraction)
    if geo.kind != "cubic" or n_intervals == 0:
        return out
    lo, hi = robot.angle_limits()
    finite = np.isfinite(lo) & np.isfinite(hi)
    if not finite.any():
        return out
    span = (hi - lo)[finite]
    m = np.maximum(frac * span, ik_options.limit_margin)
    p_lo, p_hi = cubic_piece_range(geo.spline.cspl)
    dip = ((p_lo[:, finite] < lo[finite] + m) | (p_hi[:, finite] > hi[finite] - m)).any(axis=1)
    if not dip.any():
        return out
    pieces = np.flatnonzero(dip)
    rows = np.clip(np.searchsorted(geo.row_s, geo.s[pieces], side="right") - 1, 0, n_intervals - 1)
    out[rows] = True
    return out


def _reference_targets(path, joint_path, ik_options) -> list[pin.SE3] | None:
    """The IK target of every reached dense row (the waypoints and the straight-line / slerp
    targets between them, as the tracker made them); None if they do not line up."""
    from retarget.ik.path import dense_targets

    seq = dense_targets(path.poses, ik_options.max_step_position, ik_options.max_step_rotation)
    n = len(joint_path.reached_dense())
    wi = np.asarray(joint_path.waypoint_index, int)[: joint_path.reached_count]
    ks = [i for i, (_, k) in enumerate(seq) if k >= 0]
    if len(seq) < n or not np.array_equal(np.asarray(ks[: len(wi)]), wi):
        return None
    return [T for T, _ in seq[:n]]


def densify(robot, joint_path, targets, intervals, geo, ik_options, free_axes=None, counts=None):
    """``joint_path`` (a successful one) with sub-waypoints solved by IK inside every dense
    interval in ``intervals`` (reached dense rows i, i + 1): ``counts[j]`` (default 1) of
    them, evenly spaced between the two rows' targets (``targets``, one per row: straight line
    and slerp), each solved from the spline ``geo``'s point at the same fraction of the
    interval in s, to the dense tolerance. A sub-waypoint that does not converge, or jumps, is
    left out. Returns (new JointPath, new targets, rows added)."""
    from dataclasses import replace

    from retarget.ik.path import _solver_for

    o = ik_options
    Q = np.array(joint_path.reached_dense(), float)
    W = joint_path.reached_count
    wi = np.asarray(joint_path.waypoint_index, int)
    ik = _solver_for(robot, o).ik
    ik.set_free_axes(free_axes)
    rs = geo.row_s
    counts = np.ones(len(intervals), int) if counts is None else np.asarray(counts, int)
    jobs = [
        (int(i), (j + 1) / (c + 1))
        for i, c in zip(intervals, counts, strict=True)
        for j in range(int(c))
    ]
    if not jobs:
        return joint_path, targets, 0
    ss = np.array([rs[i] + f * (rs[i + 1] - rs[i]) for i, f in jobs])
    X0 = _configurations(robot, geo(ss, 0))
    new_rows: dict[int, list[tuple[np.ndarray, pin.SE3]]] = {}
    for n, (i, f) in enumerate(jobs):
        T = _interpolate(targets[i], targets[i + 1], f)
        ok = ik.converge(T, o.tol_dense_position, o.tol_dense_orientation, o.max_iterations, X0[n])
        q = ik.q.copy()
        if not ok:
            continue
        prev = new_rows[i][-1][0] if new_rows.get(i) else Q[i]
        jump = max(
            np.abs(pin.difference(robot.model, prev, q)).max(),
            np.abs(pin.difference(robot.model, q, Q[i + 1])).max(),
        )
        if jump <= o.max_joint_jump:
            new_rows.setdefault(i, []).append((q, T))
    if not new_rows:
        return joint_path, targets, 0
    rows, tg, old_of_new = [], [], []
    for i in range(len(Q)):
        rows.append(Q[i])
        tg.append(targets[i])
        old_of_new.append(i)
        for q, T in new_rows.get(i, ()):
            rows.append(q)
            tg.append(T)
            old_of_new.append(-1)
    new_of_old = {old: new for new, old in enumerate(old_of_new) if old >= 0}
    wi_new = wi.copy()
    wi_new[:W] = [new_of_old[int(i)] for i in wi[:W]]
    added = len(rows) - len(Q)
    return replace(joint_path, q_dense=np.array(rows), waypoint_index=wi_new), tg, added


def _interpolate(A: pin.SE3, B: pin.SE3, f: float) -> pin.SE3:
    """The pose a fraction ``f`` from A to B: straight line and slerp."""
    rel = pin.log3(A.rotation.T @ B.rotation)
    return pin.SE3(
        A.rotation @ pin.exp3(f * rel), A.translation + f * (B.translation - A.translation)
    )


@dataclass(frozen=True, eq=False)
class OnPath:
    """What :func:`keep_on_path` produced: the (densified) joint path, its trajectory and
    :class:`PathQuality` (both None when fewer than two waypoints were reached), the rows
    added and the rounds spent; ``pieces``: with ``split_at``, the
    :class:`retarget.plan.phases.TimedPiece` s (approach, interaction); ``jerk_note``: why no
    jerk-bounded timing was found, when one was asked for and not found.

    With ``pieces``, ``trajectory`` (the two joined at rest) is built on first use: a phased
    plan joins them with the rest of its phases instead, and reads it only when it has none."""

    joint_path: object
    _trajectory: object
    quality: PathQuality | None
    rows_added: int
    rounds: int
    pieces: tuple | None = None
    jerk_note: str = ""
    _join: Any = field(default=None, repr=False)

    @property
    def trajectory(self):
        """The timed trajectory (None when fewer than two waypoints were reached)."""
        if self._trajectory is None and self._join is not None:
            object.__setattr__(self, "_trajectory", self._join())
            object.__setattr__(self, "_join", None)
        return self._trajectory

    @property
    def deviation(self) -> PathDeviation:
        return (
            self.quality.deviation
            if self.quality is not None
            else PathDeviation(math.nan, math.nan)
        )

    @property
    def ok(self) -> bool:
        return self.quality is not None and self.quality.ok


def keep_on_path(
    robot,
    path,
    joint_path,
    timing_options=None,
    tolerance=None,
    ik_options=None,
    *,
    split_at: int | None = None,
    measure: bool = True,
) -> OnPath:
    """Densify ``joint_path`` where its timed curve leaves ``path``'s reference by more than
    ``tolerance`` (see the module doc), time it, and measure the deviation at 1 kHz.

    ``path`` is the :class:`retarget.path.waypoints.CartesianPath` the joint path was solved on,
    with the same ``ik_options`` (its dense targets are rebuilt from them). A joint path that
    did not reach every waypoint is timed over its reached prefix without densification.

    ``split_at``: the index of a waypoint (the grasp) where the arm stops: the path before it
    and the path after it are each a curve of their own (checked, densified and timed apart,
    :func:`retarget.plan.phases.time_pieces`; ``OnPath.pieces``), and ``trajectory`` is the two
    joined at rest there. ``measure`` False leaves ``quality`` None (the caller measures the
    trajectory it builds from the pieces, :func:`path_quality`)."""
    from dataclasses import replace

    from retarget.errors import TrajectoryLimitError
    from retarget.ik.options import IkOptions
    from retarget.timing.options import TimingOptions
    from retarget.timing.toppra import time_parameterize

    tol = tolerance if tolerance is not None else PathTolerance()
    if not isinstance(tol, PathTolerance):
        raise PathToleranceError(f"tolerance must be a PathTolerance, got {type(tol).__name__}")
    to = timing_options if timing_options is not None else TimingOptions()
    io = ik_options if ik_options is not None else IkOptions()
    jp = joint_path
    if jp.reached_count < 2:
        return OnPath(jp, None, None, 0, 0)
    added = rounds = 0
    targets = None
    checked = None  # (joint path, its curves by rows) of the last check: reused for timing
    if jp.success:
        free = getattr(path, "free_axes", None)
        free = None if free is None or not np.any(free) else np.asarray(free, bool)
        limit = 4 * len(jp.reached_dense()) + 64  # rows at most: bounds the time spent
        for rounds in range(1, tol.max_rounds + 1):  # noqa: B007
            ratio, geo, curves = _curve_ratio(robot, path, jp, to, tol, io, split_at)
            checked = (jp, curves)
            bad = np.flatnonzero(ratio > 1.0)
            if not bad.size:
                break
            if targets is None:
                targets = _reference_targets(path, jp, io)
                if targets is None:
                    log.debug("dense targets do not line up with the joint path: not densified")
                    break
            # The spline's deviation falls about as h²: split an interval in n + 1 parts.
            counts = np.clip(np.ceil(np.sqrt(ratio[bad])) - 1, 1, 3).astype(int)
            if len(targets) + counts.sum() > limit:
                break
            jp, targets, n = densify(robot, jp, targets, bad, geo, io, free, counts)
            if n == 0:
                break
            added += n
        else:
            rounds = tol.max_rounds
    notes: list[str] = []

    curves = checked[1] if checked is not None and checked[0] is jp else {}

    def timer(Q, name: str = "whole") -> object:
        geo = curves.get(name)
        try:
            return time_parameterize(robot, Q, to, geometric=geo)
        except TrajectoryLimitError as exc:
            if not to.jerk_limit:
                raise
            # No jerk-bounded timing of this path (a PCHIP path, only C¹): the plan says so.
            notes.append(str(exc))
            return time_parameterize(robot, Q, replace(to, jerk_limit=False), geometric=geo)

    pieces = None
    if split_at is not None and _splits(jp, split_at):
        from retarget.plan.phases import PhasePiece, assemble_phases, time_pieces

        pieces = time_pieces(robot, jp, split_at, timer)
        parts = [PhasePiece(p.name, p.q, 0.0, p.trajectory, p.waypoint_times) for p in pieces]

        def join():
            return assemble_phases(robot, parts, to).trajectory

        trajectory = join() if measure else None  # not measured: joined on first use
    else:
        join = None
        trajectory = timer(jp)
    jerk_note = notes[0] if notes else ""
    quality = (
        path_quality(robot, path, trajectory, tol, to, io, added, jerk_note) if measure else None
    )
    return OnPath(jp, trajectory, quality, added, rounds, pieces, jerk_note, join)


def path_quality(
    robot, path, trajectory, tolerance, timing_options, ik_options, rows_added=0, jerk_note=""
) -> PathQuality:
    """The :class:`PathQuality` of ``trajectory`` (with its ``waypoint_times``) on ``path``:
    the tool's deviation between the waypoints and the smallest joint margin over the whole
    trajectory, both at ``tolerance.rate_hz`` (1 kHz)."""
    deviation, sampled = _measure(robot, path, trajectory, tolerance.rate_hz)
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


def _splits(joint_path, split_at: int) -> bool:
    """The waypoint ``split_at`` is reached and lies strictly inside the reached rows."""
    W = int(joint_path.reached_count)
    if not 0 <= split_at < W:
        return False
    row = int(np.asarray(joint_path.waypoint_index)[split_at])
    return 0 < row < len(joint_path.reached_dense()) - 1


class _Rows:
    """A stretch of a joint path's rows, shaped like a JointPath for :func:`curve_deviation`."""

    def __init__(self, q: np.ndarray, waypoint_index: np.ndarray):
        self._q = q
        self.waypoint_index = waypoint_index
        self.reached_count = len(waypoint_index)

    def reached_dense(self) -> np.ndarray:
        return self._q


class _Poses:
    """Waypoints ``poses`` (and ``free_axes``) of a stretch of a Cartesian path."""

    def __init__(self, poses, free_axes):
        self.poses = tuple(poses)
        self.free_axes = free_axes


class _SplitCurve:
    """Two geometric paths end to end in one parameter (the second shifted by the first's
    length): where :func:`densify` reads its IK seeds from."""

    def __init__(self, a, b):
        self.a, self.b = a, b
        self.off = float(a.row_s[-1])
        self.row_s = np.concatenate([a.row_s, b.row_s[1:] + self.off])

    def __call__(self, ss: np.ndarray, order: int = 0) -> np.ndarray:
        ss = np.asarray(ss, float)
        out = np.empty((len(ss), self.a.X.shape[1]))
        first = ss <= self.off
        for geo, m, shift in ((self.a, first, 0.0), (self.b, ~first, self.off)):
            if m.any():
                out[m] = geo.X[:1] if geo.spline is None else geo(ss[m] - shift, order)
        return out


def _curve_ratio(robot, path, jp, to, tol, io, split_at):
    """Per dense interval, the spline's deviation over ``refine`` × the tolerance (1.5 at
    least where it dips into the joint-limit margin); the curve densification seeds from
    (the whole path's spline, or with ``split_at`` the two pieces' own); and the curves by
    the piece they were built on ("whole", or "approach" and "interaction", as
    :func:`retarget.plan.phases.time_pieces` names its pieces), for the timing to reuse."""
    from retarget.timing.geometric import geometric_path

    if split_at is None or not _splits(jp, split_at):
        geo = geometric_path(robot, jp, to)
        parts = [(path, jp, geo)]
        curves = {"whole": geo}
    else:
        Q = np.asarray(jp.reached_dense(), float)
        W = int(jp.reached_count)
        wi = np.asarray(jp.waypoint_index, int)[:W]
        r = int(wi[split_at])
        free = getattr(path, "free_axes", None)
        ga = geometric_path(robot, Q[: r + 1], to)
        gb = geometric_path(robot, Q[r:], to)
        parts = [
            (_Poses(path.poses[: split_at + 1], free), _Rows(Q[: r + 1], wi[: split_at + 1]), ga),
            (_Poses(path.poses[split_at:W], free), _Rows(Q[r:], wi[split_at:] - r), gb),
        ]
        geo = _SplitCurve(ga, gb)
        curves = {"approach": ga, "interaction": gb}
    ratios = []
    for sub_path, rows, g in parts:
        dpos, dang = curve_deviation(robot, sub_path, rows, g)
        ratio = np.maximum(dpos / (tol.refine * tol.position), dang / (tol.refine * tol.angle))
        ratios.append(
            np.where(_margin_dips(robot, g, io, len(dpos)), np.maximum(ratio, 1.5), ratio)
        )
    return np.concatenate(ratios), geo, curves
