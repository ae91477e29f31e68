"""Keeping the tool on its path: the joint path densified where its timed curve leaves the
reference, then timed (the measure: :mod:`retarget.path.tolerance`).

``keep_on_path`` gets a plan within the tolerance by densifying the joint path where the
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
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pinocchio as pin

from retarget.errors import TrajectoryLimitError
from retarget.ik.options import IkOptions
from retarget.ik.path import dense_targets, solver_for
from retarget.path.segment import segment_deviation, tool_poses, waypoint_arrays
from retarget.path.tolerance import (
    PathDeviation,
    PathQuality,
    PathTolerance,
    PathToleranceError,
    path_quality,
)
from retarget.plan.phases import PhasePiece, assemble_phases, time_pieces
from retarget.timing.coordinates import coordinate_map, joint_layout
from retarget.timing.geometric import cubic_piece_range, geometric_path
from retarget.timing.options import TimingOptions
from retarget.timing.toppra import time_parameterize
from robots import Robot

__all__ = ["OnPath", "curve_deviation", "densify", "keep_on_path"]

log = logging.getLogger(__name__)


_CHECKS = np.arange(1, 8) / 8.0  # where each spline interval is checked


def curve_deviation(robot: Robot, path, joint_path, geo) -> tuple[np.ndarray, np.ndarray]:
    """Per dense interval of ``joint_path`` (its reached rows), the worst position [m] and
    angle [rad] deviation of the spline ``geo`` (:func:`retarget.timing.geometric_path`
    of the same rows) from its segment, at 7 interior points of each interval."""
    Q = joint_path.reached_dense()
    n = len(Q) - 1
    if n < 1 or geo.spline is None:
        return np.zeros(max(n, 0)), np.zeros(max(n, 0))
    rs = geo.row_s
    ss = (rs[:-1, None] + np.diff(rs)[:, None] * _CHECKS[None, :]).ravel()
    X = geo(ss, 0)
    Qs = _configurations(robot, X)
    p, R = tool_poses(robot, Qs)
    W = joint_path.reached_count
    wi = np.asarray(joint_path.waypoint_index, int)[:W]
    interval = np.repeat(np.arange(n), len(_CHECKS))
    seg = np.minimum(np.maximum(np.searchsorted(wi, interval, side="right") - 1, 0), W - 2)
    P, Rw, free = waypoint_arrays(path, W)
    dpos, dang = segment_deviation(p, R, seg, P, Rw, free, refine=False)
    return dpos.reshape(n, -1).max(axis=1), dang.reshape(n, -1).max(axis=1)


def _configurations(robot: Robot, X: np.ndarray) -> np.ndarray:
    """(K, nv) joint coordinates to (K, nq) configurations."""
    if robot.model.nq == robot.model.nv:
        return np.asarray(X, float)
    return coordinate_map(joint_layout(robot.model)).configurations(np.asarray(X, float))


def _margin_dips(robot: Robot, geo, ik_options, n_intervals: int) -> np.ndarray:
    """(n_intervals,) bool: the dense intervals where the cubic spline ``geo`` dips into the
    stated limit margin (``limit_margin_fraction`` of a joint's range; the IK's points keep
    a little more, ``retarget.ik.problem.SPLINE_SLACK``), exactly, per cubic piece."""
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
    seq = dense_targets(path.poses, ik_options.max_step_position, ik_options.max_step_rotation)
    n = len(joint_path.reached_dense())
    wi = np.asarray(joint_path.waypoint_index, int)[: joint_path.reached_count]
    ks = [i for i, (_, k) in enumerate(seq) if k >= 0]
    if len(seq) < n or not np.array_equal(np.asarray(ks[: len(wi)]), wi):
        return None
    return [T for T, _ in seq[:n]]


def densify(
    robot: Robot, joint_path, targets, intervals, geo, ik_options, free_axes=None, counts=None
):
    """``joint_path`` (a successful one) with sub-waypoints solved by IK inside every dense
    interval in ``intervals`` (reached dense rows i, i + 1): ``counts[j]`` (default 1) of
    them, evenly spaced between the two rows' targets (``targets``, one per row: straight line
    and slerp), each solved from the spline ``geo``'s point at the same fraction of the
    interval in s, to the dense tolerance. A sub-waypoint that does not converge, or jumps, is
    left out. Returns (new JointPath, new targets, rows added)."""
    o = ik_options
    Q = np.array(joint_path.reached_dense(), float)
    W = joint_path.reached_count
    wi = np.asarray(joint_path.waypoint_index, int)
    ik = solver_for(robot, o).ik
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
    robot: Robot,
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
    tol = tolerance if tolerance is not None else PathTolerance()
    if not isinstance(tol, PathTolerance):
        raise PathToleranceError(f"tolerance must be a PathTolerance, got {type(tol).__name__}")
    to = timing_options if timing_options is not None else TimingOptions()
    io = ik_options if ik_options is not None else IkOptions()
    jp = joint_path
    if jp.reached_count < 2:
        return OnPath(jp, None, None, 0, 0)
    added = rounds = 0
    checked = None  # (joint path, its curves by rows) of the last check: reused for timing
    if jp.success:
        jp, added, rounds, checked = _densified(robot, path, jp, to, tol, io, split_at)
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


def _densified(robot: Robot, path, jp, to, tol, io, split_at):
    """Rounds of :func:`densify` on the successful joint path ``jp`` until its curve keeps
    ``tol`` (at most ``tol.max_rounds``, a bounded number of rows): (the joint path, the rows
    added, the rounds spent, (the joint path last checked, its curves by piece) or None)."""
    added = rounds = 0
    targets = None
    checked = None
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
    return jp, added, rounds, checked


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


def _curve_ratio(robot: Robot, path, jp, to, tol, io, split_at):
    """Per dense interval, the spline's deviation over ``refine`` × the tolerance (1.5 at
    least where it dips into the joint-limit margin); the curve densification seeds from
    (the whole path's spline, or with ``split_at`` the two pieces' own); and the curves by
    the piece they were built on ("whole", or "approach" and "interaction", as
    :func:`retarget.plan.phases.time_pieces` names its pieces), for the timing to reuse."""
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
