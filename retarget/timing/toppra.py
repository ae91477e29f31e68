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

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from retarget.errors import InvalidTimingOptionError, TimingInfeasibleError, TrajectoryLimitError
from retarget.identity_cache import IdentityCache
from retarget.timing.spline import CubicSplinePath

__all__ = [
    "MAX_RATE_HZ",
    "GeometricPath",
    "LimitReport",
    "TimingOptions",
    "Trajectory",
    "check_limits",
    "check_rate",
    "ensure_toppra",
    "geometric_path",
    "require_limits",
    "time_parameterize",
]

log = logging.getLogger(__name__)

#: Longest trajectory [s] accepted from TOPP-RA; beyond it the limits count as infeasible.
MAX_DURATION = 3600.0
#: Highest output sampling rate [Hz] accepted. The trajectory is exact at any time
#: (``Trajectory.sample``); above the 1 kHz of the limit check the samples add nothing but
#: size (a 5 s plan at 1e5 Hz would write a plan.json of about 60 MB).
MAX_RATE_HZ = 1000.0


@dataclass(frozen=True)
class TimingOptions:
    """How :func:`time_parameterize` times a path.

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
    times ``speed³``), checked at ``check_rate_hz`` with the other limits (:mod:`retarget.timing.jerk`);
    off, the accelerations are piecewise constant (they jump at the TOPP-RA grid points).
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

        if not (_real(self.speed) and 0.0 < self.speed <= 1.0):
            raise bad("speed", "a number in (0, 1]")
        if self.acceleration_scale is not None and not (
            _real(self.acceleration_scale) and 0.0 < self.acceleration_scale <= 1.0
        ):
            raise bad("acceleration_scale", "None or a number in (0, 1]")
        check_rate(self.rate_hz, "TimingOptions.rate_hz")
        for name in ("check_rate_hz", "merge_tolerance", "tolerance"):
            v = getattr(self, name)
            if not (_real(v) and v > 0 and math.isfinite(v)):
                raise bad(name, "a finite number > 0")
        for name in ("grid_per_segment", "min_gridpoints", "max_gridpoints"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise bad(name, "an integer >= 1")
        if self.refine_stretch is not None and not (
            _real(self.refine_stretch) and self.refine_stretch >= 1.0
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


def _real(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_rate(rate_hz: object, name: str = "rate_hz") -> float:
    """``rate_hz`` as a float if it is a usable output rate: finite, > 0 and at most
    :data:`MAX_RATE_HZ`; otherwise :class:`InvalidTimingOptionError` naming ``name``.

    No lower floor is needed: every waypoint's time is among the samples whatever the rate
    (``Trajectory.waypoint_times``), so even ``1e-6`` Hz keeps the waypoints, the start and
    the end."""
    if not (_real(rate_hz) and rate_hz > 0):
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


def _layout(model: pin.Model) -> tuple[int, ...]:
    """Per velocity coordinate, how many configuration coordinates hold it: 1 (revolute,
    prismatic) or 2 (continuous: cos, sin). Read from the model once (each read of
    ``model.nqs`` crosses the binding; a plan asks dozens of times)."""
    return _LAYOUTS.fetch((model,), lambda: _read_layout(model))


_LAYOUTS = IdentityCache(16)


def _read_layout(model: pin.Model) -> tuple[int, ...]:
    out: list[int] = []
    for j in range(1, model.njoints):
        nqj, nvj = model.nqs[j], model.nvs[j]
        if nqj == nvj:
            out.extend([1] * nvj)
        elif nqj == 2 and nvj == 1:
            out.append(2)
        else:
            raise InvalidTimingOptionError(
                f"joint {model.names[j]!r} has {nqj} position and {nvj} velocity coordinates:"
                " only revolute, prismatic and continuous joints can be timed"
            )
    return tuple(out)


def _Coordinates(layout: tuple[int, ...]) -> _CoordinateMap:
    """The :class:`_CoordinateMap` of ``layout``, made once per layout (it holds read-only
    index arrays and no state)."""
    key = tuple(layout)
    hit = _COORDINATE_MAPS.get(key)
    if hit is None:
        hit = _CoordinateMap(key)
        if len(_COORDINATE_MAPS) >= 64:
            _COORDINATE_MAPS.clear()
        _COORDINATE_MAPS[key] = hit
    return hit


class _CoordinateMap:
    """Conversion between configurations (nq) and one coordinate per velocity (nv)."""

    def __init__(self, layout: tuple[int, ...]):
        self.layout = tuple(int(n) for n in layout)
        if any(n not in (1, 2) for n in self.layout):
            raise InvalidTimingOptionError(f"q_layout entries must be 1 or 2, got {layout}")
        iq = np.concatenate([[0], np.cumsum(self.layout)[:-1]]).astype(int)
        lay = np.array(self.layout)
        self.nv, self.nq = len(self.layout), int(lay.sum())
        self.lin_v = np.flatnonzero(lay == 1)
        self.lin_q = iq[self.lin_v]
        self.cont_v = np.flatnonzero(lay == 2)
        self.cont_q = iq[self.cont_v]
        self.vector_space = self.cont_v.size == 0
        for a in (self.lin_v, self.lin_q, self.cont_v, self.cont_q):
            a.setflags(write=False)  # shared by every user of this layout

    def angles(self, Q: np.ndarray) -> np.ndarray:
        """(N, nq) -> (N, nv), continuous angles unwrapped along the rows."""
        if self.vector_space:
            return np.array(Q, float)
        X = np.empty((Q.shape[0], self.nv))
        X[:, self.lin_v] = Q[:, self.lin_q]
        a = np.arctan2(Q[:, self.cont_q + 1], Q[:, self.cont_q])
        X[:, self.cont_v] = np.unwrap(a, axis=0)
        return X

    def configurations(self, X: np.ndarray) -> np.ndarray:
        """(N, nv) -> (N, nq)."""
        if self.vector_space:
            return np.array(X, float)
        Q = np.empty((X.shape[0], self.nq))
        Q[:, self.lin_q] = X[:, self.lin_v]
        a = X[:, self.cont_v]
        Q[:, self.cont_q] = np.cos(a)
        Q[:, self.cont_q + 1] = np.sin(a)
        return Q


#: layout -> its :class:`_CoordinateMap`.
_COORDINATE_MAPS: dict[tuple[int, ...], _CoordinateMap] = {}


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A timed joint trajectory, at rest at both ends.

    ``t`` (K,) [s] from 0; ``q`` (K, nq) configurations (a continuous joint as cos, sin);
    ``qd`` (K, nv) [rad/s or m/s] and ``qdd`` (K, nv) [rad/s² or m/s²], one column per name
    in ``joint_names``; ``q_layout`` says, per joint, whether it takes 1 column of ``q`` or 2
    (a continuous joint's cos, sin; default: 1 each). :meth:`positions_nv` gives one
    coordinate per joint (the angle of a continuous joint, unwrapped). ``stretch`` is the
    factor by which time was stretched after TOPP-RA to keep every limit between its grid
    points (1 = none); ``speed`` the speed scale used.

    ``waypoint_times`` (W,) [s], when known, are the times at which the trajectory passes its
    waypoints (for a timed :class:`retarget.ik.JointPath`, its reached waypoints; for an array
    of configurations, every row); they are always among the samples ``t``, whatever the rate.
    ``profile`` says how the accelerations behave between samples: "piecewise constant" (path
    acceleration constant between TOPP-RA grid points: the joint accelerations jump there) or
    "jerk limited" (see :mod:`retarget.timing.jerk`).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    joint_names: tuple[str, ...]
    q_layout: tuple[int, ...] | None = None
    speed: float = 1.0
    stretch: float = 1.0
    waypoint_times: np.ndarray | None = None
    profile: str = "piecewise constant"
    _positions: np.ndarray | None = field(default=None, repr=False)
    _spline: Any = field(default=None, repr=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.t, float).reshape(-1)
        K = t.shape[0]
        q = np.asarray(self.q, float).reshape(K, -1)
        qd = np.asarray(self.qd, float).reshape(K, -1)
        qdd = np.asarray(self.qdd, float).reshape(K, -1)
        names = tuple(self.joint_names)
        if qd.shape != qdd.shape or qd.shape[1] != len(names):
            raise InvalidTimingOptionError(
                f"a Trajectory needs qd and qdd of shape (K, {len(names)}) (one column per"
                f" joint name), got {qd.shape} and {qdd.shape}"
            )
        if K and np.any(np.diff(t) <= 0):
            raise InvalidTimingOptionError("Trajectory.t must be strictly increasing [s]")
        for name, a in (("t", t), ("q", q), ("qd", qd), ("qdd", qdd)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "joint_names", names)
        if self.waypoint_times is not None:
            wt = np.asarray(self.waypoint_times, float).reshape(-1)
            wt.setflags(write=False)
            object.__setattr__(self, "waypoint_times", wt)
        layout = (1,) * len(names) if self.q_layout is None else tuple(self.q_layout)
        coords = _Coordinates(layout)
        if coords.nv != len(names) or coords.nq != q.shape[1]:
            raise InvalidTimingOptionError(
                f"q_layout {layout} does not fit q of shape {q.shape} and {len(names)} joints"
            )
        object.__setattr__(self, "q_layout", layout)
        object.__setattr__(self, "_coords", coords)
        p = coords.angles(q) if self._positions is None else np.array(self._positions, float)
        if p.shape != qd.shape:
            raise InvalidTimingOptionError(
                f"positions of shape {p.shape} do not fit qd of shape {qd.shape}"
            )
        p.setflags(write=False)
        object.__setattr__(self, "_positions", p)

    @property
    def duration(self) -> float:
        """[s]"""
        return float(self.t[-1]) if len(self.t) else 0.0

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def positions_nv(self) -> np.ndarray:
        """(K, nv) one coordinate per velocity coordinate [rad or m]: for a continuous joint
        its angle (unwrapped along the trajectory), for the others ``q`` itself."""
        return self._positions

    def sample(self, rate_hz: float) -> Trajectory:
        """The same motion sampled every ``1 / rate_hz`` [s] from 0, plus its end.

        Exact (TOPP-RA's profile on the path, time-stretched) for a trajectory from
        :func:`time_parameterize`; otherwise a cubic Hermite interpolation of the samples."""
        if not (_real(rate_hz) and rate_hz > 0):
            raise InvalidTimingOptionError(f"rate_hz must be a finite number > 0, got {rate_hz!r}")
        cached = self.__dict__.get("_sampled")
        if cached is not None and cached[0] == rate_hz:
            return cached[1]  # the limit check and the path measure both sample at 1 kHz
        out = self._sample(rate_hz)
        object.__setattr__(self, "_sampled", (rate_hz, out))
        return out

    def _sample(self, rate_hz: float) -> Trajectory:
        ts = _sample_times(self.duration, rate_hz, self.waypoint_times)
        if self._spline is not None:
            X, Xd, Xdd = self._spline(ts)
        else:
            from scipy.interpolate import CubicHermiteSpline

            P = self.positions_nv()
            if len(self.t) < 2:
                X = np.repeat(P[:1], len(ts), axis=0)
                Xd = Xdd = np.zeros_like(X)
            else:
                h = CubicHermiteSpline(self.t, P, self.qd, axis=0)
                X, Xd, Xdd = h(ts), h(ts, 1), h(ts, 2)
        return Trajectory(
            t=ts,
            q=self._coords.configurations(X),
            qd=Xd,
            qdd=Xdd,
            joint_names=self.joint_names,
            q_layout=self.q_layout,
            speed=self.speed,
            stretch=self.stretch,
            waypoint_times=self.waypoint_times,
            profile=self.profile,
            _positions=X,
            _spline=self._spline,
        )

    def to_json(self) -> dict:
        """``{"t", "q", "positions", "qd", "qdd", "joint_names", "q_layout", "speed",
        "stretch", "waypoint_times", "profile"}``: ``q`` (nq columns), ``positions`` (one per
        joint)."""
        return {
            "t": self.t.tolist(),
            "q": self.q.tolist(),
            "positions": self.positions_nv().tolist(),
            "qd": self.qd.tolist(),
            "qdd": self.qdd.tolist(),
            "joint_names": list(self.joint_names),
            "q_layout": list(self.q_layout),
            "speed": self.speed,
            "stretch": self.stretch,
            "waypoint_times": None if self.waypoint_times is None else self.waypoint_times.tolist(),
            "profile": self.profile,
        }

    @classmethod
    def from_json(cls, d: dict) -> Trajectory:
        """The inverse of :meth:`to_json`."""
        try:
            return cls(
                t=d["t"],
                q=d["q"],
                qd=d["qd"],
                qdd=d["qdd"],
                joint_names=tuple(d["joint_names"]),
                q_layout=d.get("q_layout"),
                speed=float(d.get("speed", 1.0)),
                stretch=float(d.get("stretch", 1.0)),
                waypoint_times=d.get("waypoint_times"),
                profile=str(d.get("profile", "piecewise constant")),
                _positions=d.get("positions"),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidTimingOptionError(
                f"not a trajectory dict (needs t, q, qd, qdd, joint_names): {exc}"
            ) from exc


def _sample_times(duration: float, rate_hz: float, keep=None) -> np.ndarray:
    """Every ``1 / rate_hz`` [s] from 0, the end ``duration``, and the times ``keep`` (the
    waypoints'); a uniform sample closer than 1 µs to a kept time gives way to it."""
    if duration <= 0.0:
        return np.zeros(1)
    dt = 1.0 / rate_hz
    n = math.floor(duration / dt + 1e-9)
    ts = np.arange(n + 1) * dt
    if duration - ts[-1] > 1e-9:
        ts = np.append(ts, duration)
    else:
        ts[-1] = duration
    if keep is None or len(keep) == 0:
        return ts
    kept = np.clip(np.asarray(keep, float), 0.0, duration)
    kept = _sorted_unique(np.concatenate([[0.0], kept, [duration]]))
    i = np.minimum(np.maximum(np.searchsorted(kept, ts), 1), len(kept) - 1)
    near = np.minimum(np.abs(ts - kept[i - 1]), np.abs(ts - kept[i])) < 1e-6
    return _sorted_unique(np.concatenate([ts[~near], kept]))


def _sorted_unique(a: np.ndarray) -> np.ndarray:
    """``np.unique`` of a finite 1-D float array (what it computes), without the
    ``numpy.ma`` import that numpy 2.4's ``unique`` makes on its first call (7 ms of start-up)."""
    a = np.sort(a)
    if a.size > 1:
        a = a[np.concatenate([[True], a[1:] != a[:-1]])]
    return a


# --- limits ------------------------------------------------------------------------------------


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
    robot,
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


# --- TOPP-RA -------------------------------------------------------------------------------------


def ensure_toppra() -> None:
    """Import toppra now (about 0.05 s the first time, with scipy deferred: see
    :func:`_import_toppra_lazily`), so that a timed stage measures TOPP-RA, not its import."""
    _toppra()


#: Modules toppra imports at load but irmt never uses: ``matplotlib.pyplot`` (its ``plot_*``
#: helpers, 0.3 s), ``scipy.interpolate`` (its own spline classes; irmt's path is
#: :class:`retarget.timing.spline.CubicSplinePath`) and ``scipy.sparse`` (the ECOS wrapper), with
#: their parents: about 0.55 s of the CLI's start-up in all. Value: whether ``from m import
#: name`` gets a lazy stand-in for ``name`` (True) or the name must exist at import (False).
_DEFERRED = {
    "matplotlib": False,
    "matplotlib.pyplot": False,
    "scipy": False,
    "scipy.interpolate": True,
    "scipy.sparse": False,
}


class _LazyName:
    """Stands for ``module.attr`` (a class or function toppra imported by name): the real
    object is imported and used on the first call or attribute access."""

    __slots__ = ("_attr", "_module", "_obj")

    def __init__(self, module: str, attr: str):
        self._module = module
        self._attr = attr
        self._obj = None

    def _resolve(self):
        if self._obj is None:
            import importlib

            self._obj = getattr(importlib.import_module(self._module), self._attr)
        return self._obj

    def __call__(self, *args, **kwargs):
        return self._resolve()(*args, **kwargs)

    def __getattr__(self, name: str):
        return getattr(self._resolve(), name)

    def __repr__(self) -> str:
        return f"<lazy {self._module}.{self._attr}>"


def _import_toppra_lazily() -> None:
    """Import toppra without loading the modules of :data:`_DEFERRED` it imports.

    While toppra loads (and only for those of them nobody imported yet), each is a stand-in
    module in ``sys.modules``: ``import m`` binds the stand-in, whose attributes later come
    from the real module (imported on first use), and ``from m import name`` binds a
    :class:`_LazyName`. The stand-ins leave ``sys.modules`` right after, so everyone else gets
    the real modules, and toppra's own API (``toppra.SplineInterpolator``, the ``plot_*``
    helpers, the ECOS wrapper) still works: it imports what it needs when called.
    """
    import importlib
    import sys
    import types

    if "toppra" in sys.modules:
        return

    class _OnFirstUse(types.ModuleType):
        lazy_names = False

        def __getattr__(self, attr: str):
            if attr.startswith("__"):
                raise AttributeError(attr)
            if sys.modules.get(self.__name__) is self:  # toppra is loading
                if self.lazy_names:
                    return _LazyName(self.__name__, attr)
                raise AttributeError(attr)
            return getattr(importlib.import_module(self.__name__), attr)

    stand_ins = {}
    for name, lazy in _DEFERRED.items():
        if name in sys.modules:
            continue  # loaded already (a real parent with a stood-in child works too)
        mod = _OnFirstUse(name)
        mod.lazy_names = lazy
        stand_ins[name] = mod
    for name in list(stand_ins):
        parent, _, child = name.rpartition(".")
        if parent in stand_ins:
            setattr(stand_ins[parent], child, stand_ins[name])  # ``import a.b as c``
    sys.modules.update(stand_ins)
    try:
        import toppra  # noqa: F401
    finally:
        for m, mod in stand_ins.items():
            if sys.modules.get(m) is mod:
                del sys.modules[m]


def _toppra():
    _import_toppra_lazily()
    import toppra
    import toppra.algorithm
    import toppra.constraint as constraint

    if not getattr(_toppra, "quiet", False):
        # toppra logs every solve at INFO; keep our users' logs readable.
        logging.getLogger("toppra").setLevel(logging.WARNING)
        _toppra.quiet = True
        _cache_available_solvers(toppra)
    return toppra, toppra.algorithm, constraint


def _cache_available_solvers(toppra) -> None:
    """Make toppra's ``solverwrapper.available_solvers`` answer from a cache: every
    ``TOPPRA(...)`` calls it (two ``importlib.util.find_spec`` look-ups, about 0.2 ms, 7
    times a phased plan) although irmt names its solver wrapper ("seidel") and never uses
    the answer. The answer is the same tuple as toppra's own, computed once."""
    sw = toppra.solverwrapper
    original = sw.available_solvers
    if getattr(original, "_irmt_cached", False):
        return
    answer = original(output_msg=False)

    def available_solvers(output_msg=True):
        return original(output_msg=True) if output_msg else answer  # it prints: as it was

    available_solvers._irmt_cached = True
    sw.available_solvers = available_solvers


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
        velocity, acceleration = _constraint_classes()
        hit = (velocity(np.stack([-v, v], axis=1)), acceleration(np.stack([-a, a], axis=1)))
        if len(_CONSTRAINTS) >= 64:
            _CONSTRAINTS.clear()
        _CONSTRAINTS[key] = hit
    return hit


#: (v bytes, a bytes) -> the constraint pair of :func:`_constraints`.
_CONSTRAINTS: dict[tuple[bytes, bytes], tuple] = {}


def _constraint_classes():
    """The two constraint classes of :func:`_constraints` (made once, toppra imported)."""
    made = getattr(_constraint_classes, "made", None)
    if made is not None:
        return made
    _, _, constraint = _toppra()

    class _Velocity(constraint.JointVelocityConstraint):
        def _assert_valid_limits(self):
            self._format_string = ""

    class _Acceleration(constraint.JointAccelerationConstraint):
        def __init__(self, alim):
            constraint.LinearConstraint.__init__(self)
            self.alim = np.array(alim, float)
            self.dof = self.alim.shape[0]
            self.set_discretization_type(constraint.DiscretizationType.Interpolation)
            self._format_string = ""
            self.identical = True

    _constraint_classes.made = (_Velocity, _Acceleration)
    return _constraint_classes.made


class _PchipPath:
    """A toppra geometric path through the points by shape-preserving PCHIP (no overshoot)."""

    def __init__(self, s: np.ndarray, X: np.ndarray):
        from scipy.interpolate import PchipInterpolator

        self._p = PchipInterpolator(s, X, axis=0)
        self._d = self._p.derivative()
        self._dd = self._d.derivative()
        self._s = s
        self._X = X

    def __call__(self, path_positions, order: int = 0):
        return (self._p, self._d, self._dd)[order](path_positions)

    @property
    def dof(self) -> int:
        return self._X.shape[1]

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([self._s[0], self._s[-1]])

    @property
    def waypoints(self):
        return self._s, self._X

    def eval(self, s):
        return self(s, 0)

    def evald(self, s):
        return self(s, 1)

    def evaldd(self, s):
        return self(s, 2)


def _cubic_range(pp) -> tuple[np.ndarray, np.ndarray]:
    """Exact per-column (min, max), each (n,), of a scipy cubic PPoly (coefficients
    (4, m, n)): the piece ends and the real roots of the derivative inside each piece."""
    lo, hi = cubic_piece_range(pp)
    return lo.min(axis=0), hi.max(axis=0)


def cubic_piece_range(pp) -> tuple[np.ndarray, np.ndarray]:
    """Exact (min, max), each (m, n), of every piece and column of a scipy cubic PPoly
    (coefficients (4, m, n)): the piece ends and the real roots of the derivative inside."""
    c = pp.c  # c[0] τ³ + c[1] τ² + c[2] τ + c[3] on [x_i, x_i+1]
    h = np.diff(pp.x)[:, None]
    a3, a2, a1, a0 = c[0], c[1], c[2], c[3]
    p1 = ((a3 * h + a2) * h + a1) * h + a0
    lo = np.minimum(a0, p1)
    hi = np.maximum(a0, p1)
    A, B, C = 3 * a3, 2 * a2, a1
    disc = B * B - 4 * A * C
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.maximum(disc, 0.0))
        roots = ((-B + sq) / (2 * A), (-B - sq) / (2 * A), np.where(B != 0, -C / B, -1.0))
    for r in roots:
        ok = (disc >= 0) & (r > 0) & (r < h) & np.isfinite(r)
        r = np.where(ok, r, 0.0)
        pr = ((a3 * r + a2) * r + a1) * r + a0
        lo = np.minimum(lo, np.where(ok, pr, np.inf))
        hi = np.maximum(hi, np.where(ok, pr, -np.inf))
    return lo, hi


class _Profile:
    """The TOPP-RA solution as a trajectory on the geometric path: between grid points the
    path acceleration is constant (s̈ = u_k, ṡ² linear in s), as TOPP-RA assumes, so the
    positions lie exactly on the path and the joint accelerations are exact quadratics in s.

    ``path`` is a cubic PPoly-backed path (``cspl`` of :class:`CubicSplinePath`, or PCHIP)
    whose knots are all grid points; ``sd`` (N + 1,) the path speeds at the grid points."""

    def __init__(self, path, grid: np.ndarray, sd: np.ndarray):
        self.path = path
        pp = path.cspl if hasattr(path, "cspl") else path._p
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


def _path_input(robot, path) -> np.ndarray:
    Q = path.reached_dense() if hasattr(path, "reached_dense") else path
    try:
        Q = np.array(Q, float)
    except (TypeError, ValueError) as exc:
        raise InvalidTimingOptionError(
            f"the joint path must be a JointPath or an (N, nq) array, got {type(path).__name__}"
        ) from exc
    nq = robot.model.nq
    if Q.ndim != 2 or Q.shape[1] != nq or Q.shape[0] < 1:
        raise InvalidTimingOptionError(
            f"the joint path must be (N >= 1, {nq}) configurations of {robot.name}, got"
            f" shape {Q.shape}"
        )
    if not np.isfinite(Q).all():
        row = int(np.flatnonzero(~np.isfinite(Q).all(axis=1))[0])
        raise InvalidTimingOptionError(f"joint path row {row} is not finite: {Q[row].tolist()}")
    return Q


def _merge(X: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Drop rows closer than ``tol`` (max norm) to the previous kept row; the last row is kept
    (replacing a kept row within ``tol`` of it). Returns the kept rows and, per input row,
    the index of the kept row that stands for it."""
    keep = [0]
    for i in range(1, len(X)):
        if np.abs(X[i] - X[keep[-1]]).max() >= tol:
            keep.append(i)
    last = len(X) - 1
    if keep[-1] != last:
        if len(keep) > 1:
            keep[-1] = last  # the end point is exact; the one it replaces was within tol
        elif np.abs(X[last] - X[0]).max() > 0.0:
            keep.append(last)  # a path shorter than tol still ends where it should
    kept = np.asarray(keep, int)
    of = np.clip(np.searchsorted(kept, np.arange(len(X)), side="right") - 1, 0, len(kept) - 1)
    return X[kept], of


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


def _solve(toppra, algorithm, vel, acc, geometric, grid) -> _Profile | None:
    """TOPP-RA on ``grid``: the profile, or None when it finds none (or an absurd one)."""
    solver = algorithm.TOPPRA([vel, acc], geometric, gridpoints=grid, solver_wrapper="seidel")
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


@dataclass(frozen=True, eq=False)
class GeometricPath:
    """The joint-space curve a trajectory follows (what TOPP-RA times), before timing.

    ``s`` (M,) [rad]: the joint-space chord length at the kept (merged) points ``X`` (M, nv,
    one coordinate per velocity coordinate); ``row_s`` (N,) the path parameter of every input
    row (a merged row takes its kept neighbour's); ``kind`` "cubic" (a C² cubic spline through
    the points) or "pchip" (shape-preserving, used when the cubic would overshoot a position
    limit between points); ``spline(s, order)`` evaluates positions (order 0) or their first
    and second derivatives in s."""

    s: np.ndarray
    X: np.ndarray
    row_s: np.ndarray
    kind: str
    spline: Any

    def __call__(self, s: np.ndarray, order: int = 0) -> np.ndarray:
        return self.spline(s, order)


def geometric_path(robot, path, options: TimingOptions | None = None) -> GeometricPath:
    """The curve :func:`time_parameterize` would time for ``path`` (JointPath or (N, nq)
    array): merged points, chord-length parameter and the spline through them. A path of a
    single distinct point has ``s == [0]`` and no spline (``spline`` None)."""
    o = options if options is not None else TimingOptions()
    coords = _Coordinates(_layout(robot.model))
    Q = _path_input(robot, path)
    X, of = _merge(coords.angles(Q), o.merge_tolerance)
    if len(X) < 2:
        return GeometricPath(np.zeros(1), X, np.zeros(len(Q)), "point", None)
    d = np.diff(X, axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.sqrt(np.einsum("ij,ij->i", d, d)))])
    spline = CubicSplinePath(s, X)  # toppra.SplineInterpolator(s, X), without scipy
    kind = "cubic"
    lo, hi = robot.angle_limits()
    finite = np.isfinite(lo)
    if finite.any():
        p_lo, p_hi = _cubic_range(spline.cspl)
        span = (hi - lo)[finite]
        over = np.maximum(lo[finite] - p_lo[finite], p_hi[finite] - hi[finite]) / span
        if over.max() > o.tolerance:
            log.debug("cubic path overshoots a position limit by %.3g; using PCHIP", over.max())
            spline = _PchipPath(s, X)
            kind = "pchip"
    return GeometricPath(s, X, s[of], kind, spline)


def _waypoint_rows(path, n_rows: int) -> np.ndarray:
    """Rows of the timed input that are waypoints: a JointPath's reached waypoints, else all."""
    if hasattr(path, "reached_dense") and hasattr(path, "waypoint_index"):
        n = int(path.reached_count)
        return np.asarray(path.waypoint_index, int)[:n]
    return np.arange(n_rows)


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


def time_parameterize(
    robot, path, options: TimingOptions | None = None, *, geometric: GeometricPath | None = None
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
    coords = _Coordinates(_layout(robot.model))
    # ``geometric``: the curve :func:`geometric_path` gave for this same path and options
    # (a caller that checked it already need not build it twice).
    geo = geometric if geometric is not None else geometric_path(robot, path, o)
    X, s = geo.X, geo.s
    v = np.asarray(robot.v_max, float) * o.velocity_scale
    a = np.asarray(robot.a_max, float) * o.accel_scale
    if len(X) < 2:
        return _at_rest(X[0], coords, names, o)

    moving = np.abs(X - X[0]).max(axis=0) > o.merge_tolerance
    require_limits(names, moving, np.ptp(X, axis=0), v, a, "the path")
    # A joint that does not move needs no limit: a large finite one keeps toppra's maths sane.
    v = np.where(moving, v, 1e6)
    a = np.where(moving, a, 1e6)

    toppra, algorithm, _ = _toppra()
    geometric = geo.spline
    vel, acc = _constraints(v, a)
    per_segment = o.grid_per_segment
    while True:
        grid = _grid(s, o, per_segment)
        profile = _solve(toppra, algorithm, vel, acc, geometric, grid)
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
    lo, hi = robot.angle_limits()
    wp_s = geo.row_s[_waypoint_rows(path, len(geo.row_s))]
    if o.jerk_limit:
        from retarget.timing.jerk import jerk_limited

        return jerk_limited(robot, profile, stretch, coords, names, o, v, a, wp_s, (lo, hi))
    knots = np.searchsorted(grid, s)  # every knot is a grid point (exactly)
    knot_t = profile.t[knots]
    wp_t0 = np.interp(wp_s, s, knot_t)  # waypoint rows are knots: exact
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


def _clipper(lo: np.ndarray, hi: np.ndarray):
    """A function clipping (K, nv) positions into the finite position limits (in place)."""
    finite = np.flatnonzero(np.isfinite(lo) & np.isfinite(hi))
    if not finite.size:
        return lambda X: X
    lo_f, hi_f = lo[finite], hi[finite]

    def clip(X: np.ndarray) -> np.ndarray:
        X[:, finite] = np.minimum(np.maximum(X[:, finite], lo_f), hi_f)
        return X

    return clip


def _trajectory(
    profile: _Profile, c: float, coords, names, o: TimingOptions, waypoint_times, limits
) -> Trajectory:
    """The profile with time stretched by ``c``, sampled at ``o.rate_hz`` and at the
    waypoint times, positions clipped into the limits."""
    clip = _clipper(*limits)

    def evaluate(ts: np.ndarray):
        X_, Xd_, Xdd_ = profile(np.asarray(ts, float) / c)
        return clip(X_), Xd_ / c, Xdd_ / (c * c)

    ts = _sample_times(profile.duration * c, o.rate_hz, waypoint_times)
    Xs, Xd, Xdd = evaluate(ts)
    return Trajectory(
        t=ts,
        q=coords.configurations(Xs),
        qd=Xd,
        qdd=Xdd,
        joint_names=names,
        q_layout=coords.layout,
        speed=o.speed,
        stretch=c,
        waypoint_times=waypoint_times,
        _positions=Xs,
        _spline=evaluate,
    )


def _at_rest(x0: np.ndarray, coords: _Coordinates, names, o: TimingOptions) -> Trajectory:
    """A one-sample trajectory for a path that does not move."""
    X = x0[None, :]
    zeros = np.zeros_like(X)

    def evaluate(ts: np.ndarray):
        n = len(np.atleast_1d(ts))
        return np.repeat(X, n, axis=0), np.zeros((n, X.shape[1])), np.zeros((n, X.shape[1]))

    return Trajectory(
        t=np.zeros(1),
        q=coords.configurations(X),
        qd=zeros,
        qdd=zeros,
        joint_names=names,
        q_layout=coords.layout,
        speed=o.speed,
        stretch=1.0,
        waypoint_times=np.zeros(1),
        _positions=X,
        _spline=evaluate,
    )
