"""The timed joint trajectory: samples, the exact motion between them, and its JSON form."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from retarget.errors import InvalidTimingOptionError
from retarget.timing.coordinates import CoordinateMap, coordinate_map
from retarget.timing.options import is_finite_number
from retarget.timing.sampling import sample_times

__all__ = ["Trajectory", "at_rest"]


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
        coords = coordinate_map(layout)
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

    @classmethod
    def from_positions(
        cls,
        t: np.ndarray,
        positions: np.ndarray,
        qd: np.ndarray,
        qdd: np.ndarray,
        coords: CoordinateMap,
        joint_names,
        *,
        speed: float,
        stretch: float = 1.0,
        waypoint_times: np.ndarray | None = None,
        profile: str = "piecewise constant",
        evaluate=None,
    ) -> Trajectory:
        """The trajectory of samples at times ``t`` (K,) [s] given in one coordinate per joint:
        ``positions``, ``qd``, ``qdd`` (K, nv) [rad or m, per s, per s²], mapped to
        configurations by ``coords``. ``evaluate(ts)``, when given, returns the exact
        (positions, qd, qdd) at any times ``ts`` [s] (what :meth:`sample` uses); the other
        fields are the dataclass's. Every timed trajectory is made here; :meth:`from_json`
        keeps a file's configurations as written."""
        return cls(
            t=t,
            q=coords.configurations(positions),
            qd=qd,
            qdd=qdd,
            joint_names=joint_names,
            q_layout=coords.layout,
            speed=speed,
            stretch=stretch,
            waypoint_times=waypoint_times,
            profile=profile,
            _positions=positions,
            _spline=evaluate,
        )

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

    def exact_profile(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, qd, qdd) (K, nv) at the times ``ts`` (K,) [s], from the exact motion
        this trajectory was timed with (the ``evaluate`` of :meth:`from_positions`)."""
        return self._spline(ts)

    def sample(self, rate_hz: float) -> Trajectory:
        """The same motion sampled every ``1 / rate_hz`` [s] from 0, plus its end.

        Exact (TOPP-RA's profile on the path, time-stretched) for a trajectory from
        :func:`time_parameterize`; otherwise a cubic Hermite interpolation of the samples."""
        if not (is_finite_number(rate_hz) and rate_hz > 0):
            raise InvalidTimingOptionError(f"rate_hz must be a finite number > 0, got {rate_hz!r}")
        cached = self.__dict__.get("_sampled")
        if cached is not None and cached[0] == rate_hz:
            return cached[1]  # the limit check and the path measure both sample at 1 kHz
        out = self._sample(rate_hz)
        object.__setattr__(self, "_sampled", (rate_hz, out))
        return out

    def _sample(self, rate_hz: float) -> Trajectory:
        ts = sample_times(self.duration, rate_hz, self.waypoint_times)
        if self._spline is not None:
            X, Xd, Xdd = self._spline(ts)
        else:
            # Deferred: scipy.interpolate costs 0.25 s of start-up, and only a trajectory read
            # from a file (no exact motion) needs it.
            from scipy.interpolate import CubicHermiteSpline

            P = self.positions_nv()
            if len(self.t) < 2:
                X = np.repeat(P[:1], len(ts), axis=0)
                Xd = Xdd = np.zeros_like(X)
            else:
                h = CubicHermiteSpline(self.t, P, self.qd, axis=0)
                X, Xd, Xdd = h(ts), h(ts, 1), h(ts, 2)
        return Trajectory.from_positions(
            ts,
            X,
            Xd,
            Xdd,
            self._coords,
            self.joint_names,
            speed=self.speed,
            stretch=self.stretch,
            waypoint_times=self.waypoint_times,
            profile=self.profile,
            evaluate=self._spline,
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


def at_rest(x0: np.ndarray, coords: CoordinateMap, names, speed: float) -> Trajectory:
    """A one-sample trajectory at ``x0`` (nv,) [rad or m] for a path that does not move."""
    X = x0[None, :]
    zeros = np.zeros_like(X)

    def evaluate(ts: np.ndarray):
        n = len(np.atleast_1d(ts))
        return np.repeat(X, n, axis=0), np.zeros((n, X.shape[1])), np.zeros((n, X.shape[1]))

    return Trajectory.from_positions(
        np.zeros(1),
        X,
        zeros,
        zeros,
        coords,
        names,
        speed=speed,
        waypoint_times=np.zeros(1),
        evaluate=evaluate,
    )
